"""What a cell costs beyond its steps: a worker loads a scene once for its cells, finds a method once, and
Dask carries cells in batches; none of it may change a result."""


from redbench.running import cell as cell_module
from redbench.running.cell import run_cell
from redbench.running.matrix import load_matrix
from redbench.running.runner import DASK_BATCH, DASK_BATCH_TIMED_OUT, _batches


def _cells(tmp_path, methods=("gpm", "stepwise")):
    path = tmp_path / "m.toml"
    path.write_text(f'name = "m"\ndescription = "d"\ntiming_repeats = 0\n[[groups]]\nscenes = ["paper-s1"]\n'
                    f'methods = {list(methods)!r}\n'.replace("'", '"'))
    return load_matrix(path).cells


def _counting_loads(monkeypatch) -> list:
    from redbench.problem import catalog

    loads, real = [], catalog.load_problem
    monkeypatch.setattr(catalog, "load_problem", lambda name: loads.append(name) or real(name))
    monkeypatch.setattr(cell_module, "_problems", type(cell_module._problems)())
    return loads


def test_a_worker_loads_a_scene_once_for_its_cells(tmp_path, monkeypatch):
    cells = _cells(tmp_path)
    fresh = {c.method: run_cell(c).metrics for c in cells}  # the cache of another test may hold them: fine
    loads = _counting_loads(monkeypatch)
    cached = {c.method: run_cell(c).metrics for c in cells}
    assert len(loads) == 1 and cells[0].scene_digest and cells[0].scene_digest == cells[1].scene_digest
    for method, metrics in fresh.items():
        for name, value in metrics.items():
            if "step" not in name and name != "total_s":
                assert cached[method][name] == value, (method, name)


def test_a_cached_problem_that_changed_is_loaded_afresh(tmp_path, monkeypatch):
    """Planted defect: something edits the harness's cached problem between two cells. The fingerprint taken
    at load no longer matches, so the next cell loads the scene again and measures with the true problem."""
    gpm = _cells(tmp_path, ("gpm",))[0]
    loads = _counting_loads(monkeypatch)
    first = run_cell(gpm).metrics
    (problem, _), = cell_module._problems.values()
    problem.q0[0] += 0.1
    second = run_cell(gpm).metrics
    assert len(loads) == 2 and second["max_tracking_error_m"] == first["max_tracking_error_m"]
    assert cell_module._problems[(gpm.scene_path, gpm.scene_digest)][0] is not problem


def test_dask_batches_keep_the_matrix_order_and_shrink_when_cells_are_few():
    cells = list(range(400))
    batches = _batches(cells, 2)
    assert [c for b in batches for c in b] == cells and max(map(len, batches)) == DASK_BATCH
    assert all(len(b) == 1 for b in _batches(cells[:5], 2))  # 5 cells on 2 workers: one per task
    assert {len(b) for b in _batches(cells[:24], 2)} == {3}  # 24 // (4 × 2)
    assert max(map(len, _batches(cells, 2, timeout=5.0))) == DASK_BATCH_TIMED_OUT < DASK_BATCH
