"""``glshade batch``: many renders — meshes, scenes, turntable views, method and light sweeps.

The work is a list of :class:`Job` (one output image each), planned in the parent process
from the inputs and the sweep options (:mod:`~glshade.tools.batch.planning`), and rendered
by workers (:mod:`~glshade.tools.batch.workers`) that each hold **one** headless context
for their whole life, under one of the executors:

- ``workers = 1``: in this process (one Renderer, released at the end);
- local pool (default, ``workers = os.cpu_count()``): a :class:`ProcessPoolExecutor` whose
  processes start with ``spawn`` (or ``forkserver``) — never ``fork``, which would copy a
  GL context (or the driver's threads) into the child (:mod:`~glshade.tools.batch.executors`);
- Dask (``scheduler = "tcp://HOST:PORT"``, or an in-process ``LocalCluster`` of
  ``workers`` processes with ``--dask``): see :mod:`glshade.tools.batch.distributed`.

:mod:`~glshade.tools.batch.runner` hands the chunks to the executor and writes the
manifest; :mod:`~glshade.tools.batch.cli` is the command line. Modules depend one way:
planning ← workers ← executors/distributed ← runner ← cli.

Each worker keeps its Renderer in a module global (one per thread, since a GL context is
current on one thread) and the last few loaded inputs, so the views and methods of one mesh
load it once. Workers write the images themselves (atomically), so with a remote cluster
the output directory must be a path every worker sees; the parent writes the manifest.

Outputs are named ``<stem>[_<method>][_l<k>][_v<NNN>].<png|npy>``: the method part when
``--methods`` is given, ``_l<k>`` the index of the ``--lights`` set, ``_v<NNN>`` the
turntable view. A run is resumable: an output that exists is finished (writes are atomic)
and is skipped unless ``resume=False``. The manifest (``manifest.jsonl`` in the output
directory) gets one JSON line per job run: ``input``, ``params``, ``output``, ``status``
(``ok`` | ``error``), ``error``, ``seconds``, ``finished`` (UTC), ``worker``, ``render``
(the effective method, size, samples) and ``triangles``. A resumed run appends; the last
line for an output is its state. An input that cannot be rendered (missing file, broken
mesh, bad scene) gives an ``error`` line and the run goes on; the command then exits 1.

Turntable: ``N`` views of the scene's camera (the auto-framed one when the input has none)
orbiting its target about its up axis (:func:`glshade.scene.camera.orbit`), view k at
azimuth ``360 k / N`` degrees from the camera's own position; ``elevation`` (degrees above
the plane across the up axis) replaces the camera's own elevation. The lights stay fixed
in the world by default (``light_frame = "world"``: every view sees one lighting, as a
NeRF-style dataset needs); ``"camera"`` makes them orbit with the camera — the object
turns on a turntable under studio lights that stay with the viewer.

Views over a sphere: ``views = N`` spreads N eyes evenly (a Fibonacci lattice) over the
sphere around the camera's target at its distance, or over a band of elevations
(:func:`glshade.scene.camera.sphere_views`); the lights as above.
``poses = FILE`` renders the frames of a ``transforms.json`` instead (camera, size, and the
recorded lights and samples unless ``--lights`` / ``--samples`` say otherwise). A run with
views writes ``transforms.json`` beside the images (:mod:`~glshade.tools.batch.dataset`):
``--poses`` on it reproduces them bit for bit, or with ``--methods`` renders the same views
with other methods.
"""

from glshade.scene.camera import orbit
from glshade.tools.batch.cli import configure_parser, run
from glshade.tools.batch.executors import START_METHODS
from glshade.tools.batch.planning import (
    FORMATS,
    LIGHT_FRAMES,
    MANIFEST,
    MESH_EXTENSIONS,
    SCENE_EXTENSIONS,
    Job,
    Source,
    expand_inputs,
    parse_light_set,
    plan,
)
from glshade.tools.batch.runner import Summary, run_jobs
from glshade.tools.batch.scenes import build_scene
from glshade.tools.batch.workers import Worker, render_chunk, worker_state

__all__ = [
    "FORMATS",
    "LIGHT_FRAMES",
    "MANIFEST",
    "MESH_EXTENSIONS",
    "SCENE_EXTENSIONS",
    "START_METHODS",
    "Job",
    "Source",
    "Summary",
    "Worker",
    "build_scene",
    "configure_parser",
    "expand_inputs",
    "orbit",
    "parse_light_set",
    "plan",
    "render_chunk",
    "run",
    "run_jobs",
    "worker_state",
]
