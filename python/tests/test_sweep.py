"""Parameter sweeps: a 2-worker Dask LocalCluster gives exactly the sequential results, in
the order of the combinations. Only the cluster test needs Dask's `distributed`."""

import numpy as np
import pytest

import gma

GRID = {"k_c": [2.5e8, 3.5e8], "b_c": [0.05, 0.07]}


def test_combinations_are_the_product_in_order_or_the_given_list():
    assert gma.combinations({"a": [1, 2], "b": [3, 4]}) == [
        {"a": 1.0, "b": 3.0},
        {"a": 1.0, "b": 4.0},
        {"a": 2.0, "b": 3.0},
        {"a": 2.0, "b": 4.0},
    ]
    samples = [{"k_c": 3e8}, {"k_c": 2e8, "b_c": 0.06}]
    assert gma.combinations(samples) == samples
    with pytest.raises(ValueError, match=r"grid\['k_c'\] = 3.0: expected a sequence"):
        gma.combinations({"k_c": 3.0})


def test_a_local_cluster_sweep_equals_the_sequential_sweep_exactly(short_scene):
    # Dask's distributed scheduler is in the test extra; only this test needs it, and without
    # it this test fails (it does not skip).
    import distributed

    sequential = gma.sweep(short_scene, GRID)
    assert [r.overrides for r in sequential] == gma.combinations(GRID)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        parallel = gma.sweep(short_scene, GRID, client=client)
        # A batch travels to a worker (pickled with its committed state) and integrates
        # there exactly as here.
        b = gma.Batch(gma.Material(n_theta=32), 3)
        e = np.array([[0.0, -0.02, 0.0], [-0.001, -0.03, 0.004], [0.0, -0.01, -0.002]])
        b.integrate(e)
        b.update()
        remote = client.submit(lambda batch, strain: batch.integrate(strain), b, 1.1 * e).result()
        local = b.integrate(1.1 * e)
        assert np.array_equal(remote[0], local[0]) and np.array_equal(remote[1], local[1])
    assert parallel == sequential
    assert all(r.error is None for r in parallel)
    # Different parameters, different runs: the sweep does vary them.
    curves = [r.history["S22_N_per_m"] for r in sequential]
    for i in range(4):
        for j in range(i):
            same = curves[i].shape == curves[j].shape and (curves[i] == curves[j]).all()
            assert not same, f"combinations {i} and {j} ran the same history"
    for r in sequential:
        direct = gma.run_scene(short_scene, r.overrides)
        assert direct.keys() == r.history.keys()


def test_a_sweep_validates_every_combination_before_it_runs(short_scene):
    with pytest.raises(ValueError, match="did you mean `k_c`"):
        gma.sweep(short_scene, {"k_cc": [1e8]})
    with pytest.raises(ValueError, match=r"`material\.b_c` = -1"):
        gma.sweep(short_scene, {"b_c": [0.05, -1.0]})
    with pytest.raises(ValueError, match="on_error"):
        gma.sweep(short_scene, GRID, on_error="ignore")


def test_failed_runs_are_stored_when_asked(short_scene):
    # A material this soft never reaches the first stage's 10 MPa before G = 1/2: an error
    # only the run can find.
    combos = [{"k_c": 2.93e8}, {"k_c": 1e4}]
    results = gma.sweep(short_scene, combos, on_error="store")
    assert results[0].error is None and results[0].history is not None
    assert results[1].history is None
    assert results[1].error.startswith("ValueError: `stage[0].until.sigma22_mpa` = 10")
    with pytest.raises(ValueError, match="sigma22_mpa"):
        gma.sweep(short_scene, combos)
