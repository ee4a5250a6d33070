"""The setup's shortcuts against the plain computations they stand for: the serpentine
test formed in full only where it can hold, the tiled writes into the upload records, and
the vertex normals' test without the weight sums."""

from __future__ import annotations

import numpy as np
import pytest

from glshade.geometry import keypoints, normals, parallel
from glshade.meshes.mesh import Mesh


def _unit(rng, k):
    n = rng.standard_normal((3, k))
    return n / np.sqrt((n * n).sum(axis=0))


@pytest.mark.parametrize("scale", [1.0, 1e-160, 1e-300], ids=["unit", "tiny", "underflow"])
def test_prefiltered_serpentine_test_is_the_paper_test(scale):
    # random edges and normals, with exact zeros (planar: ni.E = 0), equal ends and edges
    # short enough that (ni.E)(nj.E) underflows to 0 while both are beyond the tolerance
    rng = np.random.default_rng(7)
    k = 20000
    ni, nj = _unit(rng, k), _unit(rng, k)
    edge = rng.standard_normal((3, k)) * scale
    edge[:, :500] = 0.0
    nj[:, 500:1000] = ni[:, 500:1000]
    edge[2, 1000:1500] = 0.0
    ni[:, 1000:1500] = [[0.0], [0.0], [1.0]]  # ni.E = 0 exactly
    want = ~keypoints.arch_test(ni.T, nj.T, edge.T)  # the (..., 3) form, thresholds and all
    got = np.ones(k, dtype=bool)
    idx = keypoints._serpentine_into(ni, nj, edge, got)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(idx, np.flatnonzero(want))
    assert want.any() and (~want).any()
    if scale == 1e-300:  # the case the product's sign cannot tell
        a, c = (np.einsum("zk,zk->k", n, edge) for n in (ni, nj))
        assert (want & (a * c == 0.0)).any()


@pytest.mark.parametrize("n, width", [(27, 9), (12, 12), (6, 6), (13, 4), (3, 9)])
def test_columns_into_writes_each_column_cast(n, width):
    rng = np.random.default_rng(n)
    k = 1000
    columns = [rng.standard_normal(k) * 10.0 ** rng.integers(-44, 30) for _ in range(n)]
    records = np.zeros((k + 1, n + 3), dtype=np.float32)  # wider rows, as the uploads'
    want = records.copy()
    for j, col in enumerate(columns):
        want[:k, 1 + j] = col
    parallel.columns_into(records[:k, 1 : 1 + n], columns, width)
    np.testing.assert_array_equal(records.view(np.uint32), want.view(np.uint32))


def test_columns_into_takes_strided_rows_one_column_at_a_time():
    rng = np.random.default_rng(1)
    columns = [rng.standard_normal(50) for _ in range(9)]
    records = np.zeros((50, 20), dtype=np.float32)
    parallel.columns_into(records[:, ::2][:, :9], columns)  # no contiguous rows to tile
    np.testing.assert_array_equal(records[:, 0:18:2], np.stack(columns, axis=1).astype(np.float32))
    assert not records[:, 1::2].any()


def test_unit_weight_normals_still_find_a_cancelled_vertex():
    # two copies of a triangle wound opposite ways and a third face on its far edge: at
    # vertex 0 (on the copies only) the unit face normals cancel exactly, so it has no
    # normal (ok False); vertex 3 (the third face only) has that face's
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]])
    f = np.array([[0, 1, 2], [0, 2, 1], [1, 3, 2]])
    vn = normals.vertex_normals(v, f, "mean")
    np.testing.assert_array_equal(vn.ok, [False, True, True, True])
    np.testing.assert_array_equal(vn.rows[:, 0], 0.0)
    fn = normals.face_normals(v[f])[0][2]
    np.testing.assert_allclose(vn.rows[:, 3], fn, rtol=0, atol=1e-15)
    assert not vn.plain
    # and a closed mesh, every sum far from cancelling: every vertex has its normal
    box = Mesh(
        np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]),
        np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]),
    )
    assert normals.vertex_normals(box.vertices, box.faces, "mean").plain


@pytest.mark.parametrize("threads", ["1", "2"])
def test_start_runs_beside_and_reraises(threads, monkeypatch):
    import threading

    monkeypatch.setenv("GLSHADE_THREADS", threads)
    where = []

    def work(x):
        where.append(threading.get_ident())
        return 2 * x

    result = parallel.start(work, 21)
    assert result() == 42 and result() == 42
    # on the pool with two threads (the caller goes on meanwhile), here with one
    assert (where[0] == threading.get_ident()) == (threads == "1")

    def fails():
        raise ValueError("in the pool")

    wait = parallel.start(fails) if threads == "2" else None
    if wait is not None:
        with pytest.raises(ValueError, match="in the pool"):
            wait()
    else:
        with pytest.raises(ValueError, match="in the pool"):
            parallel.start(fails)


@pytest.mark.parametrize("threads", ["1", "2"])
def test_blocks_run_with_one_blas_thread(threads, monkeypatch):
    # on the pool and in the calling thread alike: BLAS's own threads would spin beside
    # the blocks' numpy
    threadpoolctl = pytest.importorskip("threadpoolctl")
    if not [i for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"]:
        pytest.skip("numpy here has no BLAS that threadpoolctl controls")
    monkeypatch.setenv("GLSHADE_THREADS", threads)
    monkeypatch.setattr(parallel, "BLOCK", 10)
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 20)
    seen = []

    def block(sl):
        info = threadpoolctl.threadpool_info()
        seen.append({i["num_threads"] for i in info if i["user_api"] == "blas"})

    parallel.for_blocks(5, block)  # one block: in the calling thread
    parallel.for_blocks(50, block)  # five blocks
    assert len(seen) == 6 and all(s == {1} for s in seen)
