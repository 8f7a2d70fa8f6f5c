"""The ROS environment that rins forces on every process it starts.

Importing this module (the :mod:`rins_sim.ros` package imports it, and the ``rins`` command
and every node entry point go through that package) sets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` in the process environment, overriding any
value already there, so that DDS discovery and traffic stay on the loopback interface. The
variable is read by rcl when a context or node is created, so it takes effect for every
``rclpy.init`` that follows the import, and it is inherited by child processes.

Tests additionally use an isolated ``ROS_DOMAIN_ID`` (see :func:`test_domain_id`), so that
concurrent test runs on one machine cannot talk to each other.

Pipelines (``rins run``) each hold a ROS domain of their own (:func:`claim_domain`): an
``flock`` on ``domain-<id>.lock`` in a per-user runtime folder (:func:`runtime_dir`), taken
by the pipeline and inherited by every process it starts, so that the domain stays held
until the last of them has ended. Without an explicit id a free one is picked in
``[RUN_DOMAIN_MIN, RUN_DOMAIN_MAX]``, above the ids handed to tests; an explicit id
(``--domain-id`` or ``$ROS_DOMAIN_ID``) held by another pipeline is refused. With
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` the domain id is what separates two pipelines
on one machine: discovery is confined to the host, and the domain id sets the ports.
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import MutableMapping
from dataclasses import dataclass
from pathlib import Path

#: Discovery range forced on every process: loopback only.
DISCOVERY_RANGE = "LOCALHOST"

#: Lowest and highest ``ROS_DOMAIN_ID`` handed out to test runs (inclusive). Fast DDS
#: accepts 0..232; 0 (the default domain) is never used by tests.
TEST_DOMAIN_MIN = 1
TEST_DOMAIN_MAX = 200

#: Environment variable that, when set, fixes the test domain id (e.g. for debugging).
TEST_DOMAIN_ENV = "RINS_TEST_DOMAIN_ID"

#: Domain ids ``rins run`` picks from when none is given (inclusive). 232 is the largest id
#: whose Fast DDS ports stay below 65536; tests use 1..200.
RUN_DOMAIN_MIN = 201
RUN_DOMAIN_MAX = 232
DOMAIN_MAX = 232


def apply(environ: MutableMapping[str, str] | None = None) -> MutableMapping[str, str]:
    """Force the rins ROS settings into an environment mapping.

    Parameters
    ----------
    environ : MutableMapping[str, str], optional
        The mapping to modify, e.g. a copy of ``os.environ`` meant for a child process.
        Defaults to ``os.environ`` itself.

    Returns
    -------
    MutableMapping[str, str]
        The same mapping, modified in place.
    """
    env = os.environ if environ is None else environ
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = DISCOVERY_RANGE
    return env


#: Step between the domains of the parallel workers of one test run (pytest-xdist worker
#: ``gwK`` takes the run's id + K * this, wrapped into the test range): ids given to
#: different people that differ modulo this step never meet, for up to
#: ``(TEST_DOMAIN_MAX - TEST_DOMAIN_MIN + 1) // TEST_WORKER_STRIDE`` = 5 workers each.
TEST_WORKER_STRIDE = 40


def test_worker_index(environ: MutableMapping[str, str] | None = None) -> int:
    """Index K of this pytest-xdist worker (``PYTEST_XDIST_WORKER=gwK``); 0 outside xdist."""
    env = os.environ if environ is None else environ
    name = env.get("PYTEST_XDIST_WORKER", "")
    return int(name[2:]) if name.startswith("gw") and name[2:].isdigit() else 0


def test_domain_id(pid: int | None = None, worker: int | None = None) -> int:
    """Return an isolated ``ROS_DOMAIN_ID`` for a test process.

    The run's id is ``$RINS_TEST_DOMAIN_ID`` when set, else derived from the process id (of
    the pytest-xdist run's controller when there is one: ``PYTEST_XDIST_TESTRUNUID``), so
    that concurrent runs on one machine are very likely to differ. Worker K of a parallel run
    adds K * :data:`TEST_WORKER_STRIDE` to it, wrapped into the test range, so the workers of
    one run never share a domain. :func:`claim_test_domain` makes collisions between
    concurrent runs impossible as well.

    Parameters
    ----------
    pid : int, optional
        Process id to derive the domain from; defaults to the current process.
    worker : int, optional
        The pytest-xdist worker index; defaults to :func:`test_worker_index`.

    Returns
    -------
    int
        A domain id in ``[TEST_DOMAIN_MIN, TEST_DOMAIN_MAX]``.

    Raises
    ------
    ValueError
        If ``$RINS_TEST_DOMAIN_ID`` is set but is not an integer in that range.
    """
    span = TEST_DOMAIN_MAX - TEST_DOMAIN_MIN + 1
    k = test_worker_index() if worker is None else worker
    override = os.environ.get(TEST_DOMAIN_ENV)
    if override:
        try:
            value = int(override)
        except ValueError:
            value = -1
        if not TEST_DOMAIN_MIN <= value <= TEST_DOMAIN_MAX:
            msg = (
                f"{TEST_DOMAIN_ENV}={override!r} is not an integer in "
                f"[{TEST_DOMAIN_MIN}, {TEST_DOMAIN_MAX}]"
            )
            raise ValueError(msg)
        base = value - TEST_DOMAIN_MIN
    elif pid is None and os.environ.get("PYTEST_XDIST_TESTRUNUID"):
        base = int(os.environ["PYTEST_XDIST_TESTRUNUID"][:12], 16) % span
    else:
        base = (os.getpid() if pid is None else pid) % span
    return TEST_DOMAIN_MIN + (base + k * TEST_WORKER_STRIDE) % span


def apply_test(environ: MutableMapping[str, str] | None = None) -> int:
    """Force the rins ROS settings and an isolated test domain into an environment.

    Parameters
    ----------
    environ : MutableMapping[str, str], optional
        The mapping to modify; defaults to ``os.environ``.

    Returns
    -------
    int
        The ``ROS_DOMAIN_ID`` that was set.
    """
    env = apply(environ)
    domain = test_domain_id()
    env["ROS_DOMAIN_ID"] = str(domain)
    return domain


def runtime_dir() -> Path:
    """The per-user folder of the domain locks: ``$XDG_RUNTIME_DIR/rins`` or ``/tmp/rins-<uid>``.

    Created with mode 0700; refused (OSError) if it exists and belongs to another user.
    """
    xdg = os.environ.get("XDG_RUNTIME_DIR", "")
    base = Path(xdg) / "rins" if xdg and Path(xdg).is_dir() else Path(
        f"/tmp/rins-{os.getuid()}")
    base.mkdir(mode=0o700, parents=True, exist_ok=True)
    st = base.stat()
    if st.st_uid != os.getuid():
        raise OSError(f"{base} belongs to another user")
    return base


@dataclass
class DomainLock:
    """A ROS domain held by this process (and every child that inherits ``fd``)."""

    domain_id: int
    fd: int
    path: Path
    picked: bool
    """True when the id was picked, False when it was given."""

    def release(self) -> None:
        """Close this process's copy of the lock (children keep theirs)."""
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


class DomainBusy(Exception):
    """The domain asked for is held by another pipeline; ``holder`` says which."""

    def __init__(self, domain_id: int, holder: str) -> None:
        super().__init__(f"ROS domain {domain_id} is held by another rins pipeline ({holder})")
        self.domain_id = domain_id
        self.holder = holder


def _try_lock(domain_id: int, folder: Path, owner: str) -> int | None:
    return _try_lock_path(folder / f"domain-{domain_id}.lock", owner)


def _try_lock_path(path: Path, owner: str) -> int | None:
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    os.ftruncate(fd, 0)
    os.write(fd, owner.encode())
    return fd


def _holder(domain_id: int, folder: Path) -> str:
    return _holder_path(folder / f"domain-{domain_id}.lock")


def _holder_path(path: Path) -> str:
    try:
        text = path.read_text(errors="replace").strip()
    except OSError:
        text = ""
    return text or "owner unknown"


def claim_domain(domain_id: int | None, owner: str) -> DomainLock:
    """Hold a ROS domain for a pipeline: the one given, or the lowest free one.

    Parameters
    ----------
    domain_id : int or None
        The id asked for (0..``DOMAIN_MAX``), or None to pick one in
        ``[RUN_DOMAIN_MIN, RUN_DOMAIN_MAX]`` that no other pipeline holds.
    owner : str
        Written into the lock file, quoted by a pipeline that finds the domain held.

    Returns
    -------
    DomainLock

    Raises
    ------
    DomainBusy
        If ``domain_id`` is held by another pipeline, or every id of the range is.
    OSError
        If the lock folder cannot be used.
    """
    folder = runtime_dir()
    if domain_id is not None:
        fd = _try_lock(domain_id, folder, owner)
        if fd is None:
            raise DomainBusy(domain_id, _holder(domain_id, folder))
        return DomainLock(domain_id, fd, folder / f"domain-{domain_id}.lock", False)
    for d in range(RUN_DOMAIN_MIN, RUN_DOMAIN_MAX + 1):
        fd = _try_lock(d, folder, owner)
        if fd is not None:
            return DomainLock(d, fd, folder / f"domain-{d}.lock", True)
    raise DomainBusy(RUN_DOMAIN_MAX, f"all of {RUN_DOMAIN_MIN}..{RUN_DOMAIN_MAX} are held")


def claim_test_domain(environ: MutableMapping[str, str] | None = None) -> DomainLock:
    """Hold this test process's domain (:func:`test_domain_id`) and set ``ROS_DOMAIN_ID``.

    The lock (``test-domain-<id>.lock`` beside the pipelines' locks, held until the process
    ends) keeps two concurrent test runs apart even when their ids would meet: a derived id
    held by another run moves on to the next free one; an id given by
    ``$RINS_TEST_DOMAIN_ID`` (plus the worker's step) held by another run is refused.

    Returns
    -------
    DomainLock

    Raises
    ------
    DomainBusy
        If the given id is held by another test run, or every test id is.
    ValueError
        If ``$RINS_TEST_DOMAIN_ID`` is malformed.
    """
    env = apply(environ)
    first = test_domain_id()
    given = bool(os.environ.get(TEST_DOMAIN_ENV))
    folder = runtime_dir()
    owner = f"test run, pid {os.getpid()}, worker {os.environ.get('PYTEST_XDIST_WORKER', '-')}"
    span = TEST_DOMAIN_MAX - TEST_DOMAIN_MIN + 1
    for step in range(1 if given else span):
        d = TEST_DOMAIN_MIN + (first - TEST_DOMAIN_MIN + step) % span
        path = folder / f"test-domain-{d}.lock"
        fd = _try_lock_path(path, owner)
        if fd is not None:
            env["ROS_DOMAIN_ID"] = str(d)
            return DomainLock(d, fd, path, not given)
    if given:
        raise DomainBusy(first, _holder_path(folder / f"test-domain-{first}.lock"))
    raise DomainBusy(first, f"all of {TEST_DOMAIN_MIN}..{TEST_DOMAIN_MAX} are held")


apply()
