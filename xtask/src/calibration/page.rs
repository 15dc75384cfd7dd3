//! The Markdown of `docs/calibration.md`: its tables, the fitted parameters as shown, the
//! starts' stops and the conclusions drawn from the five fits.

use super::*;

/// A Markdown table; the first column (the test) is left-aligned, numbers right-aligned.
pub(super) fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut t = format!("| {} |\n", header.join(" | "));
    let numeric = |j: usize| {
        rows.iter().all(|r| {
            r[j].trim_end_matches('*').split(' ').next().is_some_and(|c| c.parse::<f64>().is_ok())
        })
    };
    t += &format!(
        "|{}\n",
        (0..header.len())
            .map(|j| if j > 0 && numeric(j) { " ---: |" } else { " --- |" })
            .collect::<String>()
    );
    for r in rows {
        t += &format!("| {} |\n", r.join(" | "));
    }
    t
}

/// The fitted value of a parameter in a report, marked `*` when the data do not determine it
/// and `b` when it ended on a bound; with its relative standard error and its profile
/// interval (relative to the value) where the data determine it.
pub(super) fn shown(out: &FitOutcome, p: Param) -> String {
    let r = out.report.parameters.iter().find(|q| q.name == p.name()).expect("every parameter");
    let mark = if r.at_bound {
        "b"
    } else if r.identifiable == Some(false) {
        "*"
    } else {
        ""
    };
    let end = |v: Option<f64>| {
        v.map_or("open".to_owned(), |v| format!("{:+.1}", 100.0 * (v / r.value - 1.0)))
    };
    match r.relative_standard_error.filter(|_| r.identifiable == Some(true)) {
        Some(rel) => {
            let profile = r
                .profile
                .as_ref()
                .map_or(String::new(), |pr| format!(" [{}, {}] %", end(pr.lower), end(pr.upper)));
            format!("{} ± {:.1} %{profile}", sig(r.value, 3), 100.0 * rel)
        }
        None => format!("{}{mark}", sig(r.value, 3)),
    }
}

/// How the starts of a fit stopped: how many converged, and the others' reasons.
pub(super) fn stops(out: &FitOutcome) -> String {
    let starts = &out.report.starts;
    let converged = starts.iter().filter(|s| s.converged).count();
    let mut reasons: Vec<(&str, usize)> = Vec::new();
    for s in starts.iter().filter(|s| !s.converged) {
        match reasons.iter_mut().find(|(n, _)| *n == s.status.name()) {
            Some((_, c)) => *c += 1,
            None => reasons.push((s.status.name(), 1)),
        }
    }
    let others: Vec<String> = reasons.iter().map(|(n, c)| format!("{n} × {c}")).collect();
    let best = &starts[out.report.best_start];
    format!(
        "{converged} of {}{}; best start {}: {}",
        starts.len(),
        if others.is_empty() {
            String::new()
        } else {
            format!(" (stopped: {})", others.join(", "))
        },
        best.index,
        match best.promised_decrease {
            Some(p) if !best.converged =>
                format!("stopped, Gauss–Newton promises {} s²", sig(p, 2)),
            _ if best.converged => "converged".to_owned(),
            _ => "stopped".to_owned(),
        }
    )
}

/// The study's findings, in words, from its numbers.
pub(super) fn conclusions(
    s: &mut String,
    data: &[Measurements],
    own: &[FitOutcome],
    scaled: &[FitOutcome],
    predicted: &[(f64, Curve)],
    relative: &[(f64, Curve)],
    anchor: usize,
) -> anyhow::Result<()> {
    let names: Vec<&str> = data.iter().map(|d| d.name.as_str()).collect();
    let rms_a: Vec<f64> = own.iter().map(|o| o.report.rms_void_ratio).collect();
    let (lo, hi) = rms_a.iter().enumerate().fold((0, 0), |(l, h), (i, &v)| {
        (if v < rms_a[l] { i } else { l }, if v > rms_a[h] { i } else { h })
    });
    // Mean residual of the first loading below LOW_STRESS_KPA, at its peak, and at the end of
    // the first unloading (zero stress), over the tests.
    let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let low: Vec<f64> = own
        .iter()
        .map(|o| {
            let r: Vec<f64> = o
                .report
                .points
                .iter()
                .filter(|p| p.branch == 0 && p.sigma_kpa < LOW_STRESS_KPA)
                .filter_map(|p| p.residual)
                .collect();
            mean(r)
        })
        .collect();
    let peak: Vec<f64> = own
        .iter()
        .map(|o| o.report.points[o.report.branches[0].last].residual.unwrap_or(f64::NAN))
        .collect();
    let end_unload: Vec<f64> = own
        .iter()
        .map(|o| o.report.points[o.report.branches[1].last].residual.unwrap_or(f64::NAN))
        .collect();
    // How much void ratio the first unloading gives back, model over data.
    let rebound: Vec<f64> = own
        .iter()
        .map(|o| {
            let (b0, b1) = (o.report.branches[0], o.report.branches[1]);
            let (peak, end) = (&o.report.points[b0.last], &o.report.points[b1.last]);
            (end.model_void_ratio - peak.model_void_ratio) / (end.void_ratio - peak.void_ratio)
        })
        .collect();
    // How far the second peak lies above the first, model and data (void ratio).
    let ratchet: Vec<(f64, f64)> = own
        .iter()
        .filter(|o| o.report.branches.len() >= 3)
        .map(|o| {
            let (first, last) = (
                &o.report.points[o.report.branches[0].last],
                &o.report.points[o.report.branches[2].last],
            );
            (last.model_void_ratio - first.model_void_ratio, last.void_ratio - first.void_ratio)
        })
        .collect();
    let worst_parts: Vec<String> = data
        .iter()
        .zip(own)
        .map(|(d, o)| {
            let outliers: Vec<usize> = o.report.outliers.iter().map(|x| x.index).collect();
            let model: Vec<f64> = o.report.points.iter().map(|p| p.model_void_ratio).collect();
            let p = parts(d, &model, &outliers);
            let labels = ["first loading (low)", "first loading (high)", "unloading", "reloading"];
            let worst = (0..4).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap_or(0);
            let best = (0..4).min_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap_or(0);
            format!("{}: worst {}, best {}", d.name, labels[worst], labels[best])
        })
        .collect();
    let rel_se = |o: &FitOutcome, p: Param| {
        o.report
            .parameters
            .iter()
            .find(|q| q.name == p.name())
            .and_then(|q| q.relative_standard_error)
    };
    let cc: Vec<f64> = own.iter().filter_map(|o| rel_se(o, Param::SigmaCc)).collect();
    // σ_cc's standard error in ln σ_cc (its relative standard error) over its profile's
    // half-width in ln σ_cc, and the plain pseudo-inverse's over the same half-width.
    let cc_profile: Vec<(f64, f64)> = own
        .iter()
        .filter_map(|o| {
            let q = o.report.parameters.iter().find(|q| q.name == Param::SigmaCc.name())?;
            let half = q.profile.as_ref()?.half_width?;
            Some((
                q.relative_standard_error? / half,
                q.unprojected_standard_error? / q.value / half,
            ))
        })
        .collect();
    let ratio_b: Vec<f64> = scaled
        .iter()
        .zip(own)
        .map(|(b, a)| b.report.rms_void_ratio / a.report.rms_void_ratio)
        .collect();
    let k_anchor = own[anchor].params.k_c;
    let factors_b: Vec<f64> = scaled.iter().map(|o| o.params.k_c / k_anchor).collect();
    let factors_c: Vec<f64> = predicted.iter().map(|c| c.0 / k_anchor).collect();
    let factors_r: Vec<f64> = relative.iter().map(|c| c.0 / k_anchor).collect();
    let ratio_c: Vec<f64> =
        predicted.iter().zip(own).map(|(c, a)| c.1.rms / a.report.rms_void_ratio).collect();
    let ratio_r: Vec<f64> =
        relative.iter().zip(own).map(|(c, a)| c.1.rms / a.report.rms_void_ratio).collect();
    let span = |v: &[f64]| {
        let (a, b) = v.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        (a, b)
    };
    let (b_min, b_max) = span(&factors_b);
    let (c_min, c_max) = span(&factors_c);
    let over: Vec<f64> = factors_c.iter().zip(&factors_b).map(|(c, b)| c / b).collect();
    let (over_min, over_max) = span(&over);
    let (r_min, r_max) = span(&factors_r);
    let (cc_min, cc_max) = span(&cc);
    let list = |v: &[f64], digits: usize| {
        v.iter()
            .zip(&names)
            .map(|(x, n)| format!("{n} {}", sig(*x, digits)))
            .collect::<Vec<_>>()
            .join(", ")
    };

    writeln!(s, "### What the study shows\n")?;
    // The words below state these facts; if a change of the model or the fit undoes one,
    // the study stops instead of writing what its numbers no longer show.
    let mut by_e0: Vec<usize> = (0..data.len()).collect();
    by_e0.sort_by(|&a, &b| data[a].initial_void_ratio.total_cmp(&data[b].initial_void_ratio));
    let facts = [
        ("the RMS grows with e₀", by_e0.windows(2).all(|w| rms_a[w[0]] <= rms_a[w[1]])),
        ("the first loading is too stiff at low stress", low.iter().all(|&x| x > 0.0)),
        ("the first loading is too compliant at its peak", peak.iter().all(|&x| x < 0.0)),
        ("the unloading ends above the data", end_unload.iter().all(|&x| x > 0.0)),
        ("the model gives back more than the sand on unloading", rebound.iter().all(|&x| x > 1.0)),
        (
            "the model's second peak lies above its first and the sand's below",
            ratchet.len() == own.len() && ratchet.iter().all(|(m, d)| *m > 0.0 && *d < 0.0),
        ),
        ("the reloading is fitted best", worst_parts.iter().all(|w| w.ends_with("best reloading"))),
        ("one factor fits within 10 % of the own fits", ratio_b.iter().all(|&r| r < 1.1)),
        ("Eqn. 61's k_c is at least 1.5 times worse", ratio_c.iter().all(|&r| r > 1.5)),
    ];
    if let Some((fact, _)) = facts.iter().find(|(_, holds)| !holds) {
        bail!(
            "the study's text says that {fact}, and its numbers no longer show it: revise \
             `conclusions` in xtask/src/calibration/page.rs"
        );
    }
    writeln!(
        s,
        "**Where the model fits and where it cannot.** Fitted on its own, each test is matched to an RMS \
         void ratio between {} ({}) and {} ({}), growing with e₀: the looser the sand, the worse. By \
         part of the test — {}. In every test the model's first loading is too stiff at low stress \
         (mean residual below {LOW_STRESS_KPA} kPa: {}; positive means the model's void ratio is above the \
         data) and too compliant at the peak (residual at 407 kPa: {}): the measured first loading is \
         nearly straight in e–log σ, with a large, irreversible, very compliant start, while the \
         model's is flat and then falls steeply. In the model the only stiffening is the Duffing \
         term, which is elastic, and the plastic compression hardens linearly (σ_cc), so the \
         irreversible strain grows in proportion to the stress, not to its logarithm; damage \
         only softens. The unloading ends too high (residual at zero stress: {}): the model \
         gives back {} times the void ratio the sand does over the unloading ({}), because the \
         cubic elastic strain that carries its loading is recovered, while the sand's compression \
         is mostly irreversible. The reloading, after the first cycle has set \
         the plastic strain, is the part fitted best; but where the sand compresses a little \
         further on the second cycle, the model stops short of its first peak (void ratio at \
         the second peak minus the first, model against data: {}): unloaded to S22 = 0 exactly, \
         its reloading does not rejoin the first loading (`docs/model.md` §9, item 7).\n",
        sig(rms_a[lo], 2),
        names[lo],
        sig(rms_a[hi], 2),
        names[hi],
        worst_parts.join("; "),
        list(&low, 2),
        list(&peak, 2),
        list(&end_unload, 2),
        {
            let (a, b) = span(&rebound);
            format!("{}–{}", sig(a, 2), sig(b, 2))
        },
        list(&rebound, 2),
        ratchet
            .iter()
            .zip(&names)
            .map(|((m, d), n)| format!("{n} {:+.4} against {:+.4}", m, d))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    let free: Vec<Param> =
        own[anchor].report.free.iter().filter_map(|n| Param::from_name(n)).collect();
    let identifiable = |o: &FitOutcome, p: Param| {
        o.report.parameters.iter().any(|q| q.name == p.name() && q.identifiable == Some(true))
    };
    let everywhere: Vec<Param> =
        free.iter().copied().filter(|&p| own.iter().all(|o| identifiable(o, p))).collect();
    let nowhere: Vec<Param> =
        free.iter().copied().filter(|&p| own.iter().all(|o| !identifiable(o, p))).collect();
    let names_of = |v: &[Param]| {
        if v.is_empty() {
            "none".to_owned()
        } else {
            v.iter().map(|p| p.name()).collect::<Vec<_>>().join(", ")
        }
    };
    let value_span = |f: &dyn Fn(&FitOutcome) -> f64| span(&own.iter().map(f).collect::<Vec<_>>());
    let (bc_lo, bc_hi) = value_span(&|o| o.params.b_c);
    let start_ratio = |o: &FitOutcome, p: Param| {
        o.report
            .parameters
            .iter()
            .find(|q| q.name == p.name())
            .map_or(f64::NAN, |q| q.value / q.start)
    };
    let (sc_lo, sc_hi) = value_span(&|o| start_ratio(o, Param::SigmaC));
    let (kt_lo, kt_hi) = value_span(&|o| o.params.k_tau / o.params.k_c);
    let l = own[anchor].params.l;
    write!(
        s,
        "**What the data determine.** Identifiable in every test: {}; in none: {}.",
        names_of(&everywhere),
        names_of(&nowhere)
    )?;
    if everywhere.contains(&Param::SigmaCc) {
        write!(
            s,
            " σ_cc, the compression hardening, is determined to {}–{} % (one standard error, the \
             directions the data do not determine projected out; with a systematic misfit this \
             measures how tightly the misfit pins it, not a confidence interval).",
            sig(100.0 * cc_min, 2),
            sig(100.0 * cc_max, 2)
        )?;
        if cc_profile.len() == own.len() {
            let (lo, hi) = span(&cc_profile.iter().map(|c| c.0).collect::<Vec<_>>());
            let (plo, phi) = span(&cc_profile.iter().map(|c| c.1).collect::<Vec<_>>());
            write!(
                s,
                " Its profile-likelihood intervals (the other five refitted, ΔSSR ≤ s²) agree: \
                 the standard error is {}–{} times their half-width, where the plain \
                 pseudo-inverse s²(JᵀJ)⁺, which lets the undetermined directions leak into it, \
                 gives {}–{} times.",
                sig(lo, 2),
                sig(hi, 2),
                sig(plo, 2),
                sig(phi, 2)
            )?;
        }
    }
    if nowhere.contains(&Param::KC) && nowhere.contains(&Param::KNn) {
        write!(
            s,
            " k_c and k_nn trade off against each other: the data see the cubic stiffness of the \
             Duffing regime, about k_c·k_nn, not k_c alone."
        )?;
    }
    if [Param::BC, Param::SigmaC, Param::KTau].iter().all(|p| nowhere.contains(p)) {
        write!(
            s,
            " b_c, σ_c and k_τ switch off: b_c ends at {}–{} m ({:.0}–{:.0} L: no damage to speak of), σ_c \
             at {}–{} of its start (no initial threshold), k_τ at {}–{} of k_c; the residuals barely \
             change along them.",
            sig(bc_lo, 2),
            sig(bc_hi, 2),
            bc_lo / l,
            bc_hi / l,
            sig(sc_lo, 1),
            sig(sc_hi, 1),
            sig(kt_lo, 1),
            sig(kt_hi, 1)
        )?;
    }
    writeln!(
        s,
        " The fit reports what the data do not determine as not identifiable rather than as \
         values.\n"
    )?;
    writeln!(
        s,
        "**The universal scaling.** With every parameter fitted on {} and a single factor on the \
         parameters Table 1 ties to k_c fitted per test (b), each test is matched within {} % of its \
         own six-parameter fit (ratios of RMS: {}). The factors, {}–{} from the loosest to the \
         densest test, are all that changes with density. So within this model the paper's claim \
         holds on real sand: refitting every parameter for each density buys nothing that one \
         stiffness factor does not. What it says about the sand is weaker: the factor carries the \
         model's shape from one density to the next, and that shape misses every test in the same \
         way (above).\n",
        names[anchor],
        sig(100.0 * (ratio_b.iter().copied().fold(1.0, f64::max) - 1.0), 2),
        list(&ratio_b, 3),
        sig(b_min, 2),
        sig(b_max, 2)
    )?;
    writeln!(
        s,
        "**The factor from e₀ alone.** Eqns. 60–61 do not predict it. Inverted at each test's e₀ (c) \
         they give factors {}–{} on OE6's fitted k_c, {}–{} times the factors the fits find (RMS {} \
         times the own fits'): A = 985 J/m² and L = 0.01 m were set for the paper's sands, not for KFS. Taken \
         relative to OE6's e₀ (c′), so that only the density dependence is tested, they give \
         {}–{} where the fits find {}–{}: with the exponent 1.8 of Eqn. 61 the stiffness changes \
         over these densities {} times as much (in log factor) as the fits need, and the RMS \
         is {} times the own fits'. The scaling with one factor holds; the formula that would predict the \
         factor from the density does not, for this sand.\n",
        sig(c_min, 2),
        sig(c_max, 2),
        sig(over_min, 2),
        sig(over_max, 2),
        list(&ratio_c, 2),
        sig(r_min, 2),
        sig(r_max, 2),
        sig(b_min, 2),
        sig(b_max, 2),
        sig((r_max / r_min).ln() / (b_max / b_min).ln(), 2),
        list(&ratio_r, 2)
    )?;
    Ok(())
}
