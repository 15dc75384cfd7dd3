//! Bad input: every kind of unusable data or configuration is an error that names the line,
//! column, key or value, and what was expected; data without a void ratio column are
//! converted as `docs/model.md` says.

use gma_fit::{FitConfig, FitError, Measurements, Problem, void_ratio_of_strain};

const GOOD: &str = "sigma_kpa,strain_percent,void_ratio\n0,0,0.9\n10,0.5,0.8905\n100,1.5,0.8715\n\
                    50,1.4,0.8734\n0,1.2,0.8772\n100,1.6,0.8696\n";

fn data_error(text: &str) -> String {
    Measurements::from_csv(text, "t", None).unwrap_err().to_string()
}

fn config_error(text: &str) -> String {
    FitConfig::from_toml(text).unwrap_err().to_string()
}

fn assert_contains(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "`{p}` not in: {message}");
    }
}

#[test]
fn bad_columns_are_named_with_the_nearest_valid_name() {
    let m = data_error("sigma_kPa,strain_percent\n0,0\n1,1\n");
    assert_contains(&m, &["unknown column `sigma_kPa`", "did you mean `sigma_kpa`"]);
    let m = data_error("sigma_kpa,strain_pct\n0,0\n1,1\n");
    assert_contains(&m, &["`strain_pct`", "did you mean `strain_percent`"]);
    let m = data_error("strain_percent,void_ratio\n0,0.9\n1,0.8\n");
    assert_contains(&m, &["no stress column", "`sigma_kpa` (kPa) or `sigma_mpa` (MPa)"]);
    let m = data_error("sigma_kpa\n0\n1\n0\n");
    assert_contains(&m, &["no strain or void ratio column"]);
    let m = data_error("sigma_kpa,sigma_mpa,void_ratio\n0,0,0.9\n");
    assert_contains(&m, &["`sigma_kpa` and `sigma_mpa` both give the stress"]);
}

#[test]
fn bad_cells_are_named_by_line_row_and_column() {
    let m = data_error("sigma_kpa,void_ratio\n0,0.9\n10,abc\n0,0.89\n");
    assert_contains(&m, &["line 3 (data row 2)", "column `void_ratio`", "\"abc\" is not a number"]);
    let m = data_error("sigma_kpa,void_ratio\n0,0.9\nNaN,0.89\n0,0.89\n");
    assert_contains(&m, &["line 3", "column `sigma_kpa` = NaN", "a finite number"]);
    let m = data_error("sigma_kpa,void_ratio\n0,0.9\n-5,0.89\n0,0.89\n");
    assert_contains(&m, &["column `sigma_kpa` = -5", "compression positive"]);
    let m = data_error("sigma_kpa,void_ratio\n0,0.9\n10,0.89,7\n");
    assert_contains(&m, &["line 3", "3 cells where the header has 2"]);
}

#[test]
fn a_curve_that_cannot_be_fitted_says_why() {
    let m = data_error("sigma_kpa,void_ratio\n0,0.9\n10,0.89\n100,0.87\n");
    assert_contains(&m, &["one branch only", "loading from 0 to 100 kPa", "at least two branches"]);
    let m = data_error("sigma_kpa,void_ratio\n10,0.9\n5,0.91\n10,0.9\n");
    assert_contains(&m, &["falls from 10 kPa (line 2)", "starts with a loading"]);
    // Six rows: five residuals, fewer than the six default free parameters.
    let data = Measurements::from_csv(GOOD, "t", None).unwrap();
    let config = FitConfig::from_toml("[material]\npreset = \"toyoura\"\n").unwrap();
    let e = Problem::new(data, &config).unwrap_err();
    assert!(matches!(e, FitError::TooFewPoints { points: 5, free: 6 }), "{e:?}");
    assert_contains(&e.to_string(), &["5 measured points", "6 free parameters", "at least 7"]);
    assert!(e.is_input());
}

#[test]
fn strain_only_data_get_their_void_ratios_from_e0_and_model_md() {
    let text = "sigma_kpa,strain\n0,0\n10,0.01\n0,0.008\n";
    let m = data_error(text);
    assert_contains(&m, &["no `void_ratio` column", "data.initial_void_ratio"]);
    let data = Measurements::from_csv(text, "t", Some(0.8)).unwrap();
    assert!(!data.void_ratio_measured);
    for p in &data.points {
        assert_eq!(p.void_ratio, void_ratio_of_strain(0.8, p.strain));
    }
    assert!((data.points[1].void_ratio - (0.8 - 1.8 * 0.01)).abs() < 1e-15);
    // With a void ratio column, e₀ is its first row and may not be given as well.
    let m = Measurements::from_csv(GOOD, "t", Some(0.9)).unwrap_err().to_string();
    assert_contains(&m, &["leave data.initial_void_ratio out"]);
    // Percent and MPa columns are converted.
    let data = Measurements::from_csv(
        "sigma_mpa,strain_percent,void_ratio\n0,0,0.9\n0.1,1.5,0.87\n0,1.2,0.877\n",
        "t",
        None,
    )
    .unwrap();
    assert_eq!(data.points[1].sigma_kpa, 100.0);
    assert_eq!(data.points[1].strain, 0.015);
}

#[test]
fn bad_fit_settings_name_the_key_the_value_and_what_was_expected() {
    let m = config_error("[material]\npreset = \"toyoura\"\n[fit]\nfree = [\"k_cc\"]\n");
    assert_contains(&m, &["fit.free[0]", "\"k_cc\"", "did you mean \"k_c\""]);
    let m = config_error("[material]\npreset = \"toyoura\"\n[fit]\nfree = [\"k_c\", \"l\"]\n");
    assert_contains(&m, &["fit.free[1]", "\"l\"", "not one"]);
    let m = config_error("[material]\npreset = \"toyoura\"\n[fit]\nstart = 3\n");
    assert_contains(&m, &["unknown key `fit.start`", "did you mean `fit.starts`"]);
    let m = config_error("[material]\npreset = \"toyoura\"\n[fitt]\nstarts = 3\n");
    assert_contains(&m, &["unknown key `fitt`", "did you mean `fit`"]);
    let m = config_error(
        "[material]\npreset = \"toyoura\"\n[fit]\nfree = [\"k_c\"]\nbounds = { k_c = [1e6, 1e7] }\n",
    );
    assert_contains(
        &m,
        &["fit.bounds.k_c", "[1000000, 10000000]", "contain the start value k_c = 2.93e8"],
    );
    let m = config_error(
        "[material]\npreset = \"toyoura\"\n[fit]\nfree = [\"k_c\"]\nbounds = { b_c = [0.01, 1.0] }\n",
    );
    assert_contains(&m, &["fit.bounds.b_c", "b_c is not in fit.free"]);
    let m = config_error(
        "[material]\npreset = \"toyoura\"\n[fit]\nfree = [\"k_c\"]\ntie = { k_tau = \"b_c\" }\n",
    );
    assert_contains(&m, &["fit.tie.k_tau", "b_c is not in fit.free"]);
    let m =
        config_error("[material]\npreset = \"toyoura\"\n[fit]\nfree = [\"k_c\", \"sigma_t\"]\n");
    assert_contains(&m, &["fit.bounds.sigma_t", "its start value is 0"]);
    let m = config_error("[material]\npreset = \"toyoura\"\n[fit]\nloss = \"soft-l1\"\n");
    assert_contains(&m, &["fit.loss", "did you mean \"soft_l1\""]);
    let m = config_error("[material]\npreset = \"toyoura\"\n[fit]\nstarts = 0\n");
    assert_contains(&m, &["fit.starts", "1..=10000"]);
    let m = config_error("[material]\npreset = \"toyoura\"\ninitial_void_ratio = 0.8\n");
    assert_contains(&m, &["material.initial_void_ratio", "the data's first void ratio"]);
    // The scene sections are the scene reader's, with its keys and messages.
    let m = config_error("[material]\npreset = \"toyoura\"\nk_c = -1.0\n");
    assert_contains(&m, &["material.k_c", "-1"]);
    let m = config_error("[material]\npreset = \"toyoura\"\n[grid]\nn_teta = 36\n");
    assert_contains(&m, &["grid.n_teta", "did you mean `grid.n_theta`"]);
}

#[test]
fn the_residual_function_refuses_values_it_cannot_evaluate() {
    let data = crate::kfs("OE12");
    let config = crate::coarse("", "free = [\"k_c\", \"k_nn\"]");
    let problem = Problem::new(data, &config).unwrap();
    let e = problem.residuals(&[1e8]).unwrap_err();
    assert_contains(&e.to_string(), &["1 values", "one value per free parameter (2: k_c, k_nn)"]);
    let e = problem.residuals(&[f64::NAN, 1e6]).unwrap_err();
    assert_contains(&e.to_string(), &["k_c = NaN", "a finite number"]);
    let e = problem.residuals(&[-1e8, 1e6]).unwrap_err();
    assert_contains(&e.to_string(), &["k_c = -100000000", "a value > 0"]);
    let r = problem.residuals(&[2.93e8, 5e4]).unwrap();
    assert_eq!(r.len(), 83, "every row but the first");
    assert!(r.iter().all(|x| x.is_finite()));
}

#[test]
fn stresses_given_in_mpa_are_read_as_kpa_and_shown_without_binary_noise() {
    // 0.002586 MPa is 2.586 kPa; the f64 `0.002586 × 1000` is 2.5860000000000003, which a
    // message meant for reading shows as 2.586 (`gma_scene::readable`, 12 digits), while the
    // value itself stays the one rounding of the cell times the exact 1000.
    let m = data_error("sigma_mpa,void_ratio\n0,0.9\n0.001,0.89\n0.002586,0.88\n");
    assert_contains(&m, &["a loading from 0 to 2.586 kPa"]);
    assert!(!m.contains("2.5860000000000003"), "{m}");
    let text = "sigma_mpa,void_ratio\n0,0.9\n0.1,0.89\n0.407089,0.88\n0.2,0.885\n";
    let data = Measurements::from_csv(text, "t", None).unwrap();
    let kpa: Vec<f64> = data.points.iter().map(|p| p.sigma_kpa).collect();
    assert_eq!(kpa, [0.0, 100.0, 0.407089 * 1000.0, 200.0]);
    assert_eq!(data.branches[0].end_kpa, 407.089, "0.407089 × 1000 rounds to 407.089");
    // A bad cell is shown as written, in MPa.
    let m = data_error("sigma_mpa,void_ratio\n0,0.9\n-0.002586,0.89\n0.003,0.88\n");
    assert_contains(&m, &["-0.002586", "a stress ≥ 0"]);
}
