"""The FastAPI application: the HTTP API of the simulation system and its browser page."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import asynccontextmanager
from dataclasses import dataclass
from importlib import resources

from fastapi import FastAPI, Query, Request
from fastapi_offline import FastAPIOffline
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response
from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from .._version import __version__
from .._checks import SuspensionError, check_int
from ..signals import INSTANTS, OUTPUTS
from ..controllers import CONTROLLER_NAMES, DEFAULT_LOWER, DEFAULT_UPPER, SEMI_ACTIVE_NAMES
from ..bodyloop import TRACKS
from ..bodysim import BODY_CONTROLLERS
from ..roads import BUMP_SIDES, ROAD_CLASSES
from . import engine, wholecar
from .budget import ServerBusy, WorkBudget
from .guards import LOOPBACK_HOSTS, RequestGuard, host_name
from .jobs import JobManager, TooManyJobs
from .uploads import ProfileStore
from .models import (
    WEB_PARAMETERS as _WEB_PARAMETERS,
    AnalyzeRequest,
    AnalyzeResponse,
    BodyAnalyzeResponse,
    BodyCompareResponse,
    BodyFrequencyPayload,
    BodySimulationPayload,
    CompareRequest,
    CompareResponse,
    ConfigResponse,
    ControllerSpec,
    ErrorResponse,
    FrequencyPayload,
    FrequencyRequest,
    FSLQRDesignRequest,
    FSLQRDesignResponse,
    JobStatus,
    LQRDesignRequest,
    LQRDesignResponse,
    MessageResponse,
    ProfileInfo,
    SimulateRequest,
    SimulationPayload,
)

__all__ = ["WebConfig", "create_app", "STATIC_FILES"]

#: The page's files and their media types: the only files the app ever serves.
STATIC_FILES = {
    "index.html": "text/html; charset=utf-8",
    "app.js": "text/javascript; charset=utf-8",
    "plot.js": "text/javascript; charset=utf-8",
    "style.css": "text/css; charset=utf-8",
    "favicon.svg": "image/svg+xml",
}

_HOST = {400: {"model": MessageResponse, "description": "A Host header that is not allowed."}}
_REFUSED = {
    400: {"model": MessageResponse, "description": "A body that is not JSON text, or a Host "
                                                   "header that is not allowed."},
    413: {"model": MessageResponse, "description": "A body longer than max_body_bytes."},
    422: {"model": ErrorResponse, "description": "Invalid or too large a request."},
}
_BUSY = {503: {"model": MessageResponse, "description": "Every worker is computing and the "
               "queue is full; retry after the Retry-After header's seconds."}}
_NOT_FOUND = {**_HOST, 404: {"model": MessageResponse, "description": "No such job."}}


@dataclass(frozen=True)
class WebConfig:
    """Limits of what one request may ask for.

    Parameters
    ----------
    max_work : int
        Car-steps one simulation request may cost: controllers x cars x (duration +
        warmup) / dt. About 0.8 million car-steps run per second on one core.
    max_steps : int
        Time steps of one car (bounds the memory of a time series).
    max_series_points : int
        Points of each returned time series; longer series are decimated.
    max_jobs : int
        Background jobs kept (finished ones are dropped oldest first).
    max_fslqr_starts : int
        Random starting points one FSLQR optimisation may ask for.
    max_body_bytes : int
        Longest request body, bytes (a compare of every controller is about 1 kB).
    max_concurrent : int
        Requests that compute at the same time, all endpoints and the job worker together.
    max_queued : int
        Requests that may wait for a worker; one more gets 503 with ``Retry-After``.
    max_memory : int
        Bytes that the requests computing at once may need together, by the estimate of
        :func:`~suspensim.web.engine.bytes_of` (a request at the default caps needs at
        most about 0.25 GiB).
    retry_after : int
        Seconds that a client refused with 503 is told to wait.
    allowed_hosts : tuple of str
        Names that a request's Host header may carry (any port); the loopback names by
        default, against DNS rebinding. Add the name of a proxy in front of the server.
    max_profile_bytes : int
        Longest profile upload (``POST /api/profiles``), bytes: 4 MiB, about 250 000 points
        of one track in CSV.
    max_profiles : int
        Uploaded profiles kept in memory; the least recently used is dropped for a new one.
    max_delay_steps : int
        Time steps of a whole car's wheelbase delay, ``(a + b) / V / dt`` (500: 19.4 km/h
        at 1 ms on a 2.7 m wheelbase): its loop has a state per step and track, and the
        exact statistics cost the cube of the states (about 1.5 s for the full car's 572
        states at 35 km/h, 10 s at 500 steps).
    """

    max_work: int = 20_000_000
    max_steps: int = 1_000_000
    max_series_points: int = 20_000
    max_jobs: int = 32
    max_fslqr_starts: int = 64
    max_body_bytes: int = 65_536
    max_concurrent: int = 2
    max_queued: int = 8
    max_memory: int = 2**30
    retry_after: int = 5
    allowed_hosts: tuple[str, ...] = LOOPBACK_HOSTS
    max_profile_bytes: int = 4 << 20
    max_profiles: int = 8
    max_delay_steps: int = 500

    def __post_init__(self):
        for name in ("max_work", "max_steps", "max_series_points", "max_jobs",
                     "max_fslqr_starts", "max_body_bytes", "max_concurrent", "max_memory",
                     "retry_after", "max_profile_bytes", "max_profiles", "max_delay_steps"):
            check_int(name, getattr(self, name), minimum=1)
        check_int("max_queued", self.max_queued, minimum=0)
        hosts = self.allowed_hosts
        if isinstance(hosts, str) or not isinstance(hosts, (tuple, list)) or not hosts:
            raise SuspensionError(f"allowed_hosts must be a non-empty tuple of host names; "
                                  f"got {hosts!r}", argument="allowed_hosts")
        for host in hosts:
            if not isinstance(host, str):
                raise SuspensionError(f"allowed_hosts must hold host names; got {host!r}",
                                      argument="allowed_hosts")
            try:
                host_name(host, port=False)
            except SuspensionError as exc:
                raise SuspensionError(f"allowed_hosts: {exc}", argument="allowed_hosts") from None
        object.__setattr__(self, "allowed_hosts", tuple(hosts))


def _field_limits(*models) -> dict[str, dict]:
    """Bounds of every numeric field, read from the models' JSON schemas for the page."""
    keys = ("type", "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")
    limits: dict[str, dict] = {}
    for model in models:
        for name, prop in model.model_json_schema()["properties"].items():
            for variant in [prop, *prop.get("anyOf", [])]:
                variant = variant.get("items", variant)
                if variant.get("type") in ("number", "integer"):
                    limits[name] = {k: variant[k] for k in keys if k in variant}
    return limits


def _message(error: dict) -> str:
    """Pydantic's message of a field's error; a choice's (``Literal``) names the field and
    the value given as well, which pydantic's own words leave out: ``instant: Input should
    be 'continuous' or 'samples'; got 'sometimes'``."""
    if error["type"] != "literal_error":
        return error["msg"]
    field = next((p for p in reversed(error["loc"]) if isinstance(p, str)), "")
    given = repr(error.get("input"))
    given = given if len(given) <= 60 else given[:57] + "..."
    return f"{field}: {error['msg']}; got {given}"


def _error(message: str, loc: tuple = ()) -> JSONResponse:
    return JSONResponse(status_code=422,
                        content={"detail": [{"loc": ["body", *loc], "msg": message,
                                             "type": "suspension_error"}]})


def create_app(config: WebConfig | None = None) -> FastAPI:
    """The application: API under ``/api``, the page at ``/``, spec at ``/openapi.json``.

    Parameters
    ----------
    config : WebConfig, optional
        Limits of the requests (default :class:`WebConfig()`).

    Examples
    --------
    >>> from fastapi.testclient import TestClient
    >>> client = TestClient(create_app(), base_url="http://127.0.0.1")
    >>> client.post("/api/design/lqr", json={"weights": [2, 1, 5, 0]}).json()["controller"]
    'lqr'
    """
    config = WebConfig() if config is None else config
    if not isinstance(config, WebConfig):
        raise SuspensionError(f"config must be a WebConfig; got {config!r}")
    budget = WorkBudget(workers=config.max_concurrent, memory=config.max_memory,
                        queue=config.max_queued, retry_after=config.retry_after)
    # a thread for every request that may compute or wait: the event loop itself only
    # parses, routes and serves the light endpoints, which stay responsive under load
    pool = ThreadPoolExecutor(max_workers=config.max_concurrent + config.max_queued,
                              thread_name_prefix="suspensim-request")
    jobs = JobManager(max_jobs=config.max_jobs, max_series_points=config.max_series_points,
                      budget=budget)
    profiles = ProfileStore(config.max_profiles)
    package = resources.files(__package__) / "static"
    static = {name: (package / name).read_bytes() for name in STATIC_FILES}

    @asynccontextmanager
    async def lifespan(app):
        yield
        jobs.shutdown()

    # Swagger UI's script and style come from the fastapi-offline package, not a CDN, so
    # /docs works without a network; ReDoc is not offered
    app = FastAPIOffline(
        redoc_url=None,
        favicon_url="/favicon.ico",
        title="suspensim",
        version=__version__,
        description="Design and evaluate active-suspension controllers (quarter car, LQR, "
                    "FSLQR, PID, passive) on bump and ISO 8608 roads. Parameter names and "
                    "JSON keys are those of the `suspensim` command line.",
        lifespan=lifespan,
    )
    app.state.config = config
    app.state.jobs = jobs
    app.state.budget = budget
    app.state.profiles = profiles
    app.add_middleware(RequestGuard, allowed_hosts=config.allowed_hosts,
                       max_body_bytes=config.max_body_bytes,
                       body_limits={"/api/profiles": config.max_profile_bytes})

    @app.exception_handler(ServerBusy)
    async def busy(request: Request, exc: ServerBusy):
        return JSONResponse(status_code=503, content={"detail": str(exc)},
                            headers={"Retry-After": str(exc.retry_after)})

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, exc: StarletteHTTPException):
        headers = dict(exc.headers or {})
        if exc.status_code == 405:
            # Starlette names the methods of the first route of the path only; GET and
            # DELETE of /api/jobs/{id} are two routes
            methods = set()
            for route in app.router.routes:
                if route.matches(request.scope)[0] != Match.NONE:
                    methods |= set(getattr(route, "methods", None) or ())
            headers["Allow"] = ", ".join(sorted(methods))
        return JSONResponse(status_code=exc.status_code, content={"detail": exc.detail},
                            headers=headers)

    @app.exception_handler(RequestValidationError)
    async def invalid(request: Request, exc: RequestValidationError):
        # FastAPI's own shape without the offending input, which may not be JSON (NaN)
        detail = [{"loc": list(e["loc"]), "msg": _message(e), "type": e["type"]}
                  for e in exc.errors()]
        return JSONResponse(status_code=422, content={"detail": detail})

    @app.exception_handler(ValueError)
    async def refuse(request: Request, exc: ValueError):
        # SuspensionError names the argument; other ValueErrors (e.g. LinAlgError) are
        # numerical failures of a request that the model bounds let through
        return _error(*engine.refusal(exc))

    async def computed(need: int, model: type[BaseModel], work: Callable[[], dict]) -> Response:
        """``work()`` in a worker thread once the budget has room for ``need`` bytes, its
        result validated against ``model`` and encoded there too (a large response would
        hold the event loop for a second)."""
        reservation = budget.reserve(need)

        def encoded() -> str:
            return model.model_validate(work()).model_dump_json()

        try:
            body = await asyncio.get_running_loop().run_in_executor(
                pool, reservation.run, encoded)
        except asyncio.CancelledError:
            reservation.cancel()
            raise
        return Response(body, media_type="application/json")

    def simulation_bytes(req: CompareRequest | SimulateRequest) -> int:
        return engine.bytes_of(req, max_series_points=config.max_series_points)

    def check_car(req):
        """The request's whole car (None: the quarter car), refused at once where it asks
        for what a whole car does not run yet or for too long a delay line."""
        car = wholecar.body_of(req)
        if car is not None:
            if isinstance(req, (CompareRequest, SimulateRequest)):
                wholecar.refuse_not_yet(req, car)
            wholecar.check_delay(req, car, config.max_delay_steps)
        elif isinstance(req, (CompareRequest, SimulateRequest)):
            wholecar.refuse_tracks(req)
        return car

    async def check_work(req: CompareRequest | SimulateRequest) -> None:
        check_car(req)
        if req.road == "profile" or req.model_fields_set & {"profile", "track", "offset",
                                                             "repeat"}:
            # off the event loop: an OpenCRG road is read again at the request's offset,
            # and a long track becomes a Profile of a million floats
            await run_in_threadpool(engine.attach_profile, req, profiles)
        steps = engine.steps_of(req)
        if steps > config.max_steps:
            raise engine.RequestError(
                f"duration: {steps:,} time steps ((duration + warmup) / dt) is more than "
                f"the limit of {config.max_steps:,}; shorten it or raise dt", ("duration",))
        work = engine.work_of(req)
        if work > config.max_work:
            raise engine.RequestError(
                f"samples: the request costs {work:,} car-steps (controllers x cars x "
                f"steps), more than the limit of {config.max_work:,}; lower samples or "
                "duration, or raise dt", ("samples",))

    # the light endpoints run on the event loop itself: no thread to wait for
    @app.get("/", include_in_schema=False)
    async def page() -> HTMLResponse:
        return HTMLResponse(static["index.html"])

    @app.get("/favicon.ico", include_in_schema=False)
    async def favicon() -> Response:
        return Response(static["favicon.svg"], media_type=STATIC_FILES["favicon.svg"])

    @app.get("/static/{name}", include_in_schema=False)
    async def static_file(name: str) -> Response:
        if name not in static:
            return JSONResponse(status_code=404, content={"detail": f"no file {name!r}"})
        return Response(static[name], media_type=STATIC_FILES[name],
                        headers={"Cache-Control": "no-cache"})

    @app.get("/api/config", response_model=ConfigResponse, responses=_HOST, tags=["config"])
    async def get_config():
        """Controllers, road classes, the paper's defaults and the request limits."""
        # built once: the JSON schemas it reads cost tens of milliseconds, and this is the
        # endpoint that must answer at once when the server is loaded
        if not cached_config:
            cached_config.append(ConfigResponse.model_validate(_config()).model_dump_json())
        return Response(cached_config[0], media_type="application/json")

    cached_config: list[str] = []

    def _config() -> dict:
        return {
            # the semi-active laws last: they run on a semi-active damper only
            "controllers": list(CONTROLLER_NAMES + SEMI_ACTIVE_NAMES),
            "semi_active_controllers": list(SEMI_ACTIVE_NAMES),
            "road_classes": dict(ROAD_CLASSES),
            "outputs": list(OUTPUTS),
            "defaults": {
                **CompareRequest.model_construct().model_dump(exclude={"controllers"}),
                **{setting: {name: list(p.default) for name, ps in _WEB_PARAMETERS.items()
                             for p in ps if p.name == setting} for setting in ("weights", "gains")},
                "lower": list(DEFAULT_LOWER), "upper": list(DEFAULT_UPPER),
                "duration": {"bump": 3.0, "random": 10.0},
            },
            "limits": {"max_work": config.max_work, "max_steps": config.max_steps,
                       "max_series_points": config.max_series_points,
                       "max_fslqr_starts": config.max_fslqr_starts,
                       "max_body_bytes": config.max_body_bytes,
                       "max_concurrent": config.max_concurrent,
                       "max_queued": config.max_queued, "max_memory": config.max_memory,
                       "max_profile_bytes": config.max_profile_bytes,
                       "max_profiles": config.max_profiles},
            "fields": _field_limits(CompareRequest, ControllerSpec, FSLQRDesignRequest,
                                    FrequencyRequest),
            "parameters": {name: [p.describe() for p in ps]
                           for name, ps in _WEB_PARAMETERS.items()},
            # a half or full car (the request's "vehicle"): its fields, corners, outputs
            "models": wholecar.model_fields(),
            "body_controllers": list(BODY_CONTROLLERS),
            # what a whole car runs on, and what it does not take yet (the page's hint)
            "body_roads": list(wholecar.BODY_ROADS),
            "body_not_yet": list(wholecar.NOT_YET),
            "tracks": list(TRACKS),
            "bump_sides": list(BUMP_SIDES),
            "instants": list(INSTANTS),
        }

    small = engine.SMALL_REQUEST_BYTES
    computing = {**_REFUSED, **_BUSY}

    @app.post("/api/design/lqr", response_model=LQRDesignResponse, responses=computing,
              tags=["design"])
    async def design_lqr(req: LQRDesignRequest):
        """Full-state LQR gain from the weights (eq. 10-14), as `suspensim design lqr`."""
        return await computed(small, LQRDesignResponse, lambda: engine.design_lqr(req))

    @app.post("/api/design/fslqr", response_model=FSLQRDesignResponse, responses=computing,
              tags=["design"])
    async def design_fslqr(req: FSLQRDesignRequest):
        """Optimise the FSLQR weights (eq. 15-18), as `suspensim design fslqr`."""
        if req.starts > config.max_fslqr_starts:
            raise engine.RequestError(f"starts must be <= {config.max_fslqr_starts}; "
                                      f"got {req.starts}", ("starts",))
        return await computed(small, FSLQRDesignResponse, lambda: engine.design_fslqr(req))

    @app.post("/api/analyze", response_model=AnalyzeResponse | BodyAnalyzeResponse,
              responses=computing,
              tags=["analysis"])
    async def analyze(req: AnalyzeRequest):
        """Exact stationary RMS on a random road, as `suspensim analyze`."""
        model = AnalyzeResponse if check_car(req) is None else BodyAnalyzeResponse
        return await computed(small, model, lambda: engine.analyze(req))

    @app.post("/api/frequency", response_model=FrequencyPayload | BodyFrequencyPayload,
              responses=computing,
              tags=["analysis"])
    async def frequency(req: FrequencyRequest):
        """Closed-loop frequency responses from the road to SWSc, DTLc and acceleration, as
        `suspensim frequency`, each controller with its settings."""
        model = FrequencyPayload if check_car(req) is None else BodyFrequencyPayload
        return await computed(small, model, lambda: engine.frequency(req))

    @app.post("/api/profiles", response_model=ProfileInfo, tags=["roads"],
              responses={**computing, 413: {"model": MessageResponse, "description":
                                            "A file longer than max_profile_bytes."}},
              openapi_extra={"requestBody": {"required": True, "content": {
                  "text/csv": {"schema": {"type": "string"}},
                  "application/octet-stream": {"schema": {"type": "string",
                                                          "format": "binary"}}}}})
    async def upload_profile(request: Request, name: str = Query(
            "profile.csv", min_length=1, max_length=200,
            description="The file's name: OpenCRG when it ends in .crg, else CSV.")):
        """Upload a road profile file, the body itself (CSV, or OpenCRG with pycrg): its id,
        tracks, points and length, for `"road": "profile", "profile": id` in simulate,
        compare and jobs. The server keeps the last `max_profiles`."""
        kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if kind in ("multipart/form-data", "application/x-www-form-urlencoded",
                    "application/json"):
            raise engine.RequestError(f"the body must be the profile file itself (Content-Type "
                                      f"text/csv or application/octet-stream); got {kind}")
        data = await request.body()
        return await computed(small + 8 * len(data), ProfileInfo,
                              lambda: profiles.add(data, name).describe())

    @app.post("/api/simulate", response_model=SimulationPayload | BodySimulationPayload,
              responses=computing,
              tags=["simulation"])
    async def simulate(req: SimulateRequest):
        """One controller on a batch of cars, as `suspensim simulate`, with the first
        car's time series."""
        await check_work(req)
        model = SimulationPayload if req.vehicle is None else BodySimulationPayload
        return await computed(simulation_bytes(req), model, lambda: engine.simulate_one(
            req, max_series_points=config.max_series_points))

    @app.post("/api/compare", response_model=CompareResponse | BodyCompareResponse,
              responses=computing,
              tags=["simulation"])
    async def compare(req: CompareRequest):
        """Several controllers on the same cars, roads and noise, with Table 4's
        improvement over passive."""
        await check_work(req)
        model = CompareResponse if req.vehicle is None else BodyCompareResponse
        return await computed(simulation_bytes(req), model,
                              lambda: engine.compare_controllers(
                                  req, max_series_points=config.max_series_points))

    @app.post("/api/jobs", response_model=JobStatus, status_code=202, tags=["jobs"],
              responses={**_REFUSED, 429: {"model": ErrorResponse,
                                           "description": "Too many unfinished jobs."}})
    async def submit_job(req: CompareRequest):
        """Start a comparison in the background; poll it with GET /api/jobs/{id}."""
        await check_work(req)
        need = simulation_bytes(req)
        budget.check(need)
        try:
            job = jobs.submit(req, need=need)
        except TooManyJobs as exc:
            return JSONResponse(status_code=429, content={"detail": [
                {"loc": ["body"], "msg": str(exc), "type": "too_many_jobs"}]})
        return job.snapshot()

    @app.get("/api/jobs/{job_id}", response_model=JobStatus, responses=_NOT_FOUND,
             tags=["jobs"])
    async def job_status(job_id: str):
        """Progress in cars finished, and the result once done."""
        return await _snapshot(jobs.get(job_id), job_id)

    @app.delete("/api/jobs/{job_id}", response_model=JobStatus, responses=_NOT_FOUND,
                tags=["jobs"])
    async def cancel_job(job_id: str):
        """Cancel a job; a running one stops after its current chunk of cars."""
        return await _snapshot(jobs.cancel(job_id), job_id)

    return app


async def _snapshot(job, job_id: str) -> Response:
    """The job's state, or 404 for an id the manager does not know (or no longer keeps);
    encoded off the event loop, a finished job's result being as large as a compare's."""
    if job is None:
        return JSONResponse(status_code=404, content={"detail": f"no job {job_id!r}"})
    snapshot = job.snapshot()
    body = await run_in_threadpool(lambda: JobStatus.model_validate(snapshot).model_dump_json())
    return Response(body, media_type="application/json")
