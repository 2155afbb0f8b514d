"""Export a designed law as an FMI 2.0 co-simulation FMU built on the C99 export."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._checks import SuspensionError, check_positive, optional_import
from ._version import __version__
from .closedloop import discretise_plant
from .controllers.base import Controller
from .controllers.fslqr import FSLQR
from .export import (
    _IDENTIFIER,
    Precision,
    _check_date,
    _check_prefix,
    _comment,
    _Writer,
    c_sources,
    exportable_law,
)
from .signals import MEASUREMENTS, STATES, signal
from .vehicle import PAPER_VEHICLE, QuarterCar, VehicleBatch

__all__ = [
    "FMI_HEADERS",
    "PLANT_INPUTS",
    "PLANT_OUTPUTS",
    "FMUExport",
    "fmu_files",
    "plant_fmu_files",
    "write_fmu",
    "write_plant_fmu",
]

#: The FMI 2.0 headers an FMU's sources include, copied from FMPy's ``c-code`` folder
#: (the Modelica Association's files, 2-clause BSD licence, stated in each header).
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")

# SI base-unit exponents of every unit the FMU names (FMI 2.0 section 2.2.2)
_UNITS = {
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s^2": {"m": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "s": {"s": 1},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "kg": {"kg": 1},
}
#: The plant FMU's outputs at sample k, in order: the state of eq. 1, the body acceleration
#: with the force u[k] acting (eq. 7) and the performance outputs SWSc, DTLc (eq. 5).
PLANT_OUTPUTS = (*STATES, "sprung_acceleration", "swsc", "dtlc")
#: The plant FMU's inputs: the force and the road velocity, held over the step (eq. 2).
PLANT_INPUTS = ("force", "road_velocity")
# a doStep whose size differs from the sample time by more than this is refused
_STEP_TOLERANCE = 1e-9


@dataclass(frozen=True)
class FMUExport:
    """What :func:`write_fmu` wrote.

    Attributes
    ----------
    path : Path
        The ``.fmu`` archive.
    model_identifier : str
        The FMU's C name: its binary is ``binaries/<platform>/<model_identifier>.so``.
    guid : str
        The ``guid`` of ``modelDescription.xml``, a hash of the law's code.
    inputs, outputs : tuple of str
        The names of the FMU's inputs and outputs (a law: its measurements and
        ``force``; the car: :data:`PLANT_INPUTS` and :data:`PLANT_OUTPUTS`).
    binary : str or None
        The archive member of the compiled binary; None for a source-only FMU.
    note : str
        Why there is no binary, when there is none.
    """

    path: Path
    model_identifier: str
    guid: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    binary: str | None
    note: str = ""


@dataclass(frozen=True)
class _Parameter:
    name: str
    expression: str  # a C expression of the law's code that gives the value
    unit: str | None
    description: str


def _parameters(controller: Controller, law, P: str, p: str) -> list[_Parameter]:
    """The law's numbers as calculated parameters, each read from the C99 export's code."""
    params = [_Parameter("sample_time", f"{P}_DT", "s", "sample time of the law")]
    if isinstance(controller, FSLQR):
        return params + [
            _Parameter("K1", f"{P}_K1", "N/m", "LQR gain on the suspension travel"),
            _Parameter("K3", f"{P}_K3", "N.s/m", "LQR gain on the body velocity (K4 = -K3)"),
            _Parameter("a_travel", f"{P}_A_TRAVEL", "N/m", "eq. 22 coefficient of the travel"),
            _Parameter("a_acc", f"{P}_A_ACC", "kg", "eq. 22 coefficient of the acceleration"),
            _Parameter("a_force", f"{P}_A_FORCE", None, "eq. 22 coefficient of the last force"),
        ]
    names = MEASUREMENTS[law.measures]
    nc = law.n_states
    for i in range(nc):
        params += [_Parameter(f"Ac[{i + 1},{j + 1}]", f"{p}_Ac[{i}][{j}]", None,
                              "law state matrix, c[k+1] = Ac c[k] + Bc m[k]")
                   for j in range(nc)]
    for i in range(nc):
        params += [_Parameter(f"Bc[{i + 1},{j + 1}]", f"{p}_Bc[{i}][{j}]", None,
                              f"law input matrix, column {names[j]}")
                   for j in range(len(names))]
    params += [_Parameter(f"Cc[{i + 1}]", f"{p}_Cc[{i}]", None,
                          "law output row, u[k] = Cc c[k] + Dc m[k]") for i in range(nc)]
    params += [_Parameter(f"Dc[{j + 1}]", f"{p}_Dc[{j}]", None,
                          f"feed-through of {names[j]} to the force"
                          + (" (-K of eq. 14)" if law.measures == "state" else ""))
               for j in range(len(names))]
    return params


@dataclass(frozen=True)
class _Variable:
    name: str
    unit: str | None
    description: str
    expression: str = ""  # an output's C expression of the instance ``inst``
    dependencies: tuple[int, ...] = ()  # an output's inputs, by position


@dataclass(frozen=True)
class _Model:
    """What the FMI functions wrap: the C names, the variables and the step of one model."""

    ident: str
    dt: float
    description: str
    about: str  # the wrapper's opening comment
    inputs: tuple[_Variable, ...]
    outputs: tuple[_Variable, ...]
    params: tuple[_Parameter, ...]
    helpers: str  # C functions the output expressions call
    step: str  # C statement that advances ``inst->model`` over one sample
    wrong: str  # what SetReal says about a variable that is not an input


def _law_model(ident: str, law, controller: Controller) -> _Model:
    names = MEASUREMENTS[law.measures]
    nm = len(names)
    args = ", ".join(f"inst->u[{i}]" for i in range(nm))
    about = f"""Value references: 0..{nm - 1} the measurements ({", ".join(names)}), {nm} the force,
 * {nm + 1}.. the law's numbers (calculated parameters, read from {ident}.c).
 *
 * Timing: the force at a communication point t_k is u[k] = Cc c[k] + Dc m[k], from the
 * inputs m[k] set at t_k (fmi2GetReal steps a copy of the law's state); fmi2DoStep(t_k, h)
 * advances the law to k + 1 with those inputs."""
    helpers = f"""static fmi2Real {ident}_force(const {ident}_instance *inst)
{{
    /* u[k] from the current inputs without advancing the law: step a copy */
    {ident}_state copy = inst->model;
    return (fmi2Real){ident}_step(&copy, {args});
}}
"""
    inputs = tuple(_Variable(n, signal(n).unit, f"{signal(n).description}, sampled at t_k")
                   for n in names)
    force = _Variable("force", "N", "u[k], held from t_k to t_k+1; positive pushes the body "
                      "up and the wheel down", f"{ident}_force(inst)",
                      tuple(int(j) for j in np.flatnonzero(law.Dc[0] != 0.0)))
    return _Model(ident, law.dt,
                  f"suspensim {controller.name} law at {law.dt!r} s: "
                  f"{', '.join(names)} in, force out", about, inputs, (force,),
                  tuple(_parameters(controller, law, ident.upper(), ident)), helpers,
                  f"(void){ident}_step(&inst->model, {args});",
                  "only the measurements can be set; re-export to change the law")


def _wrapper(model: _Model, guid: str) -> str:
    """The FMI 2.0 co-simulation functions around ``<ident>.c``."""
    ident = model.ident
    P, ni = ident.upper(), len(model.inputs)
    cases = "\n".join(
        f"        case {ni + i}: value[i] = (fmi2Real)({expr}); break;"
        for i, expr in enumerate([v.expression for v in model.outputs]
                                 + [q.expression for q in model.params]))
    return f"""/*
 * {ident}_fmi2.c: FMI 2.0 co-simulation interface of {ident}.c (suspensim {__version__}).
 * {model.about}
 * A step h must equal {P}_DT: the model runs at its sample time only
 * (canHandleVariableCommunicationStepSize = false).
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "{ident}.c"

#define {P}_GUID "{guid}"

typedef struct {{
    {ident}_state model;
    fmi2Real u[{ni}];
    fmi2Real time;
    fmi2CallbackFunctions functions;
    char name[256];
    fmi2Boolean logging;
}} {ident}_instance;

static void {ident}_log(const {ident}_instance *inst, fmi2Status status, const char *format, ...)
{{
    char message[512];
    va_list ap;
    if (inst == NULL || inst->functions.logger == NULL) {{
        return;
    }}
    if (status != fmi2Error && !inst->logging) {{
        return;
    }}
    va_start(ap, format);
    vsnprintf(message, sizeof message, format, ap);
    va_end(ap);
    inst->functions.logger(inst->functions.componentEnvironment, inst->name, status,
                           status == fmi2Error ? "logStatusError" : "logAll", "%s", message);
}}

{model.helpers}
const char *fmi2GetTypesPlatform(void) {{ return fmi2TypesPlatform; }}
const char *fmi2GetVersion(void) {{ return fmi2Version; }}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{{
    (void)nCategories;
    (void)categories;
    (({ident}_instance *)c)->logging = loggingOn;
    return fmi2OK;
}}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{{
    {ident}_instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL) {{
        return NULL;
    }}
    inst = ({ident}_instance *)functions->allocateMemory(1, sizeof *inst);
    if (inst == NULL) {{
        return NULL;
    }}
    inst->functions = *functions;
    inst->logging = loggingOn;
    strncpy(inst->name, instanceName ? instanceName : "{ident}", sizeof inst->name - 1);
    if (fmuType != fmi2CoSimulation) {{
        {ident}_log(inst, fmi2Error, "{ident} is a co-simulation FMU only");
        functions->freeMemory(inst);
        return NULL;
    }}
    if (fmuGUID == NULL || strcmp(fmuGUID, {P}_GUID) != 0) {{
        {ident}_log(inst, fmi2Error, "GUID %s does not match this FMU's %s",
                    fmuGUID ? fmuGUID : "(null)", {P}_GUID);
        functions->freeMemory(inst);
        return NULL;
    }}
    {ident}_init(&inst->model);
    return inst;
}}

void fmi2FreeInstance(fmi2Component c)
{{
    {ident}_instance *inst = ({ident}_instance *)c;
    if (inst != NULL) {{
        inst->functions.freeMemory(inst);
    }}
}}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{{
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    (({ident}_instance *)c)->time = startTime;
    return fmi2OK;
}}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {{ (void)c; return fmi2OK; }}
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {{ (void)c; return fmi2OK; }}
fmi2Status fmi2Terminate(fmi2Component c) {{ (void)c; return fmi2OK; }}

fmi2Status fmi2Reset(fmi2Component c)
{{
    {ident}_instance *inst = ({ident}_instance *)c;
    {ident}_init(&inst->model);
    memset(inst->u, 0, sizeof inst->u);
    inst->time = 0.0;
    return fmi2OK;
}}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{{
    const {ident}_instance *inst = (const {ident}_instance *)c;
    size_t i;
    for (i = 0; i < nvr; ++i) {{
        if (vr[i] < {ni}) {{
            value[i] = inst->u[vr[i]];
            continue;
        }}
        switch (vr[i]) {{
{cases}
        default:
            {ident}_log(inst, fmi2Error, "no Real variable has value reference %u",
                        (unsigned)vr[i]);
            return fmi2Error;
        }}
    }}
    return fmi2OK;
}}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{{
    {ident}_instance *inst = ({ident}_instance *)c;
    size_t i;
    for (i = 0; i < nvr; ++i) {{
        if (vr[i] >= {ni}) {{
            {ident}_log(inst, fmi2Error, "value reference %u is not an input: "
                        "{model.wrong}", (unsigned)vr[i]);
            return fmi2Error;
        }}
        inst->u[vr[i]] = value[i];
    }}
    return fmi2OK;
}}

static fmi2Status {ident}_none(fmi2Component c, size_t nvr, const char *kind)
{{
    if (nvr == 0) {{
        return fmi2OK;
    }}
    {ident}_log((const {ident}_instance *)c, fmi2Error, "this FMU has no %s variables", kind);
    return fmi2Error;
}}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{{ (void)vr; (void)value; return {ident}_none(c, nvr, "Integer"); }}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{{ (void)vr; (void)value; return {ident}_none(c, nvr, "Boolean"); }}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{{ (void)vr; (void)value; return {ident}_none(c, nvr, "String"); }}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{{ (void)vr; (void)value; return {ident}_none(c, nvr, "Integer"); }}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{{ (void)vr; (void)value; return {ident}_none(c, nvr, "Boolean"); }}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{{ (void)vr; (void)value; return {ident}_none(c, nvr, "String"); }}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{{
    {ident}_instance *inst = ({ident}_instance *)c;
    {ident}_instance *copy = ({ident}_instance *)*state;
    if (copy == NULL) {{
        copy = ({ident}_instance *)inst->functions.allocateMemory(1, sizeof *copy);
        if (copy == NULL) {{
            return fmi2Error;
        }}
    }}
    *copy = *inst;
    *state = copy;
    return fmi2OK;
}}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{{
    {ident}_instance *inst = ({ident}_instance *)c;
    const {ident}_instance *saved = (const {ident}_instance *)state;
    inst->model = saved->model;
    memcpy(inst->u, saved->u, sizeof inst->u);
    inst->time = saved->time;
    return fmi2OK;
}}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{{
    {ident}_instance *inst = ({ident}_instance *)c;
    if (state != NULL && *state != NULL) {{
        inst->functions.freeMemory(*state);
        *state = NULL;
    }}
    return fmi2OK;
}}

static fmi2Status {ident}_unsupported(fmi2Component c, const char *what)
{{
    {ident}_log((const {ident}_instance *)c, fmi2Error, "%s is not supported", what);
    return fmi2Error;
}}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{{ (void)state; (void)size; return {ident}_unsupported(c, "fmi2SerializedFMUstateSize"); }}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{{ (void)state; (void)bytes; (void)size; return {ident}_unsupported(c, "fmi2SerializeFMUstate"); }}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{{ (void)bytes; (void)size; (void)state; return {ident}_unsupported(c, "fmi2DeSerializeFMUstate"); }}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{{
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    return {ident}_unsupported(c, "fmi2GetDirectionalDerivative");
}}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{{
    (void)vr; (void)nvr; (void)order; (void)value;
    return {ident}_unsupported(c, "fmi2SetRealInputDerivatives (canInterpolateInputs=false)");
}}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{{
    (void)vr; (void)nvr; (void)order; (void)value;
    return {ident}_unsupported(c, "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder=0)");
}}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{{
    {ident}_instance *inst = ({ident}_instance *)c;
    const fmi2Real off = communicationStepSize - {P}_DT;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (off > {_STEP_TOLERANCE!r} * {P}_DT || -off > {_STEP_TOLERANCE!r} * {P}_DT) {{
        {ident}_log(inst, fmi2Error, "communication step %.17g s at t = %.17g s refused: the "
                    "model runs at its sample time %.17g s only", communicationStepSize,
                    currentCommunicationPoint, (double){P}_DT);
        return fmi2Error;
    }}
    {model.step}
    inst->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}}

fmi2Status fmi2CancelStep(fmi2Component c) {{ return {ident}_unsupported(c, "fmi2CancelStep"); }}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{{ (void)s; (void)value; return {ident}_unsupported(c, "fmi2GetStatus"); }}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{{
    if (s == fmi2LastSuccessfulTime) {{
        *value = (({ident}_instance *)c)->time;
        return fmi2OK;
    }}
    return {ident}_unsupported(c, "fmi2GetRealStatus");
}}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{{ (void)s; (void)value; return {ident}_unsupported(c, "fmi2GetIntegerStatus"); }}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{{ (void)s; (void)value; return {ident}_unsupported(c, "fmi2GetBooleanStatus"); }}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{{ (void)s; (void)value; return {ident}_unsupported(c, "fmi2GetStringStatus"); }}
"""


def _xml(root: ET.Element) -> str:
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _model_description(model: _Model, guid: str, date: str) -> str:
    ident, ni, no = model.ident, len(model.inputs), len(model.outputs)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": ident, "guid": guid,
        "description": model.description, "generationTool": f"suspensim {__version__}",
        "generationDateAndTime": f"{date}T00:00:00Z",
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": ident, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "false", "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "false", "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "false", "providesDirectionalDerivative": "false"})
    files = ET.SubElement(cs, "SourceFiles")
    ET.SubElement(files, "File", {"name": f"{ident}_fmi2.c"})
    used = [v.unit for v in (*model.inputs, *model.outputs, *model.params) if v.unit]
    units = ET.SubElement(root, "UnitDefinitions")
    for unit in dict.fromkeys(used):
        ET.SubElement(ET.SubElement(units, "Unit", {"name": unit}), "BaseUnit",
                      {k: str(v) for k, v in _UNITS[unit].items()})
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logStatusError", "description": "errors"})
    ET.SubElement(cats, "Category", {"name": "logAll", "description": "everything else"})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stepSize": repr(model.dt)})
    variables = ET.SubElement(root, "ModelVariables")

    def variable(v, vr, causality, variability, real, initial=None):
        attrs = {"name": v.name, "valueReference": str(vr), "causality": causality,
                 "variability": variability, "description": v.description}
        if initial:
            attrs["initial"] = initial
        if v.unit:
            real = {"unit": v.unit, **real}
        ET.SubElement(ET.SubElement(variables, "ScalarVariable", attrs), "Real", real)

    # inputs and outputs change at the communication points only: discrete
    for i, v in enumerate(model.inputs):
        variable(v, i, "input", "discrete", {"start": "0.0"})
    for i, v in enumerate(model.outputs):
        variable(v, ni + i, "output", "discrete", {}, initial="calculated")
    for i, q in enumerate(model.params):
        variable(q, ni + no + i, "calculatedParameter", "fixed", {}, initial="calculated")
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    initial = ET.SubElement(structure, "InitialUnknowns")
    for i, v in enumerate(model.outputs):
        feeds = " ".join(str(j + 1) for j in v.dependencies)
        for parent in (outputs, initial):
            ET.SubElement(parent, "Unknown", {"index": str(ni + i + 1), "dependencies": feeds})
    for i in range(len(model.params)):
        ET.SubElement(initial, "Unknown", {"index": str(ni + no + i + 1), "dependencies": ""})
    return _xml(root)


def _build_description(ident: str) -> str:
    # the FMI 3.0 layout, which FMI 2.0.4 adopted for source FMUs
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": ident})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    ET.SubElement(files, "SourceFile", {"name": f"{ident}_fmi2.c"})
    return _xml(root)


def _fmi_headers() -> dict[str, str]:
    fmpy = optional_import("fmpy", "fmu", "the FMU export's FMI 2.0 headers")
    folder = Path(fmpy.__file__).parent / "c-code"
    return {name: (folder / name).read_text(encoding="utf-8") for name in FMI_HEADERS}


def _check_identifier(model_identifier) -> str:
    try:
        ident = _check_prefix(model_identifier)
    except SuspensionError:
        raise SuspensionError(
            "model_identifier must be a C identifier of 1-31 letters, digits and "
            f"underscores, not starting with a digit; got {model_identifier!r}",
            argument="model_identifier") from None
    if ident.startswith("fmi2"):
        raise SuspensionError(f"model_identifier must not start with 'fmi2' (the FMI "
                              f"functions' names); got {ident!r}",
                              argument="model_identifier")
    return ident


def fmu_files(
    controller: Controller,
    *,
    model_identifier: str = "law",
    car: QuarterCar = PAPER_VEHICLE,
    dt: float = 1e-3,
    precision: Precision = "double",
    date: str | None = None,
) -> dict[str, str]:
    """The text members of a source FMU of the law of ``controller``: ``{path: text}``.

    ``modelDescription.xml`` (written with :mod:`xml.etree.ElementTree`, which escapes
    every value), ``sources/<id>.h`` and ``sources/<id>.c`` (the C99 export, the one
    place the law's numbers are written), ``sources/<id>_fmi2.c`` (the FMI 2.0
    co-simulation functions around it, including ``<id>.c``), the FMI 2.0 headers and
    ``sources/buildDescription.xml``.

    Inputs are the law's measurements by name and unit (:data:`~suspensim.signals.MEASUREMENTS`:
    ``suspension_travel`` m and ``sprung_acceleration`` m/s^2 for a sensor law, the four
    states for full-state LQR), the output is ``force`` in N, the law's numbers are
    calculated parameters (read from the C code, not settable: the stability check was made
    for them), the step is fixed at ``dt``.

    Parameters
    ----------
    controller : Controller
        Any registered law that stabilises ``car`` (full-state LQR included).
    model_identifier : str
        The FMU's C name (1-31 letters, digits, underscores; not starting with a digit).
    car, dt, precision, date
        As in :func:`suspensim.export.c_sources`.

    Raises
    ------
    SuspensionError
        A bad identifier or option, or a half or full car (argument ``vehicle``: the FMU
        holds a quarter car's law; :func:`suspensim.export.c_sources` writes a whole
        car's); UnstableDesignError for a law that does not stabilise the nominal car.
    ImportError
        Without FMPy (``pip install 'suspensim[fmu]'``), whose copy of the FMI 2.0
        headers goes into the FMU.
    """
    if not isinstance(car, QuarterCar):
        raise SuspensionError(
            f"the FMU export takes a quarter car's law (one force, inputs by the quarter "
            f"car's names); got {car!r}: export a half or full car's law as C "
            "(suspensim.export.c_sources; on the command line, export c)",
            argument="vehicle")
    ident = _check_identifier(model_identifier)
    date = _check_date(date)
    law_c = c_sources(controller, car=car, dt=dt, precision=precision, prefix=ident,
                      date=date, measures=("sensors", "state"))
    law, _ = exportable_law(controller, car=car, dt=dt, precision=precision,
                            measures=("sensors", "state"))
    return _files(_law_model(ident, law, controller), law_c, date)


def _files(model: _Model, sources: dict[str, str], date: str) -> dict[str, str]:
    """Every text member of the FMU of ``model`` whose own C code is ``sources``."""
    ident = model.ident
    digest = hashlib.sha256("\0".join([ident, *sources.values()]).encode()).hexdigest()
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_OID, digest)) + "}"
    files = {"modelDescription.xml": _model_description(model, guid, date)}
    files.update({f"sources/{k}": v for k, v in sources.items()})
    files[f"sources/{ident}_fmi2.c"] = _wrapper(model, guid)
    files.update({f"sources/{k}": v for k, v in _fmi_headers().items()})
    files["sources/buildDescription.xml"] = _build_description(ident)
    return files


def _plant_sources(car: QuarterCar, dt: float, ident: str, date: str):
    """C99 ``<ident>.h`` / ``<ident>.c`` of the car sampled at ``dt`` (the simulator's
    numbers) and the feed-through of the force to each output."""
    batch = VehicleBatch.repeat(car, 1)
    Phi, Gu, Gw = (a[0] for a in discretise_plant(batch, dt))
    m = car.matrices()
    # output rows over [x; u]: the state, ys[1] of eq. 7, yr[0:2] of eq. 5
    C = np.vstack([np.eye(4), m.Cs[1], m.Cr[0], m.Cr[1]])
    D = np.concatenate([np.zeros(4), m.Ds[1], m.Dr[0], m.Dr[1]])
    w = _Writer(ident, "double")
    P, p = w.P, w.p
    rows = ",\n    ".join(w.array(r) for r in Phi)
    outs = ",\n    ".join(w.array(r) for r in C)
    consts = "\n".join(f"#define {P}_{k.upper()} {w.macro(v)}" for k, v in car.to_dict().items())
    header = _comment([
        f"{ident}.h: the quarter car of suspensim {__version__} sampled every {dt!r} s ({date}).",
        "",
        "x[k+1] = Phi x[k] + Gu u[k] + Gw w[k]: the exact zero-order hold of eq. 2 over DT,",
        "with the force u (N, up on the body, down on the wheel) and the road velocity",
        "w = zr' (m/s) held over the step; x = [zs - zu, zu - zr, zs', zu'] (eq. 1).",
        "Outputs at sample k, in order: " + ", ".join(PLANT_OUTPUTS) + "; the body",
        "acceleration is taken with u[k] acting (eq. 7), SWSc and DTLc as eq. 5.",
        "Vehicle (SI): " + ", ".join(f"{k} = {float(v)!r}" for k, v in car.to_dict().items()),
    ]) + f"""#ifndef {P}_H
#define {P}_H

#define {P}_DT {w.macro(dt)} /* sample time, s */
#define {P}_OUTPUTS {len(PLANT_OUTPUTS)}
{consts}

typedef struct {{
    double x[4]; /* [zs - zu, zu - zr, zs', zu'] at sample k */
}} {p}_state;

/* At rest: x = 0. */
void {p}_init({p}_state *state);

/* Output i (0..{P}_OUTPUTS - 1) at sample k with the force u[k] acting. */
double {p}_output(const {p}_state *state, int i, double force);

/* Advance to k + 1 with u[k] (N) and w[k] = zr' (m/s) held over the step. */
void {p}_step({p}_state *state, double force, double road_velocity);

#endif /* {P}_H */
"""
    source = _comment([f"{ident}.c: the car described in {ident}.h."]) + f"""#include "{ident}.h"

static const double {p}_Phi[4][4] = {{
    {rows}
}};
static const double {p}_Gu[4] = {w.array(Gu[:, 0])};
static const double {p}_Gw[4] = {w.array(Gw[:, 0])};
static const double {p}_C[{P}_OUTPUTS][4] = {{
    {outs}
}};
static const double {p}_D[{P}_OUTPUTS] = {w.array(D)};

void {p}_init({p}_state *state)
{{
    int i;
    for (i = 0; i < 4; ++i) {{
        state->x[i] = 0.0;
    }}
}}

double {p}_output(const {p}_state *state, int i, double force)
{{
    double y = {p}_D[i] * force;
    int j;
    for (j = 0; j < 4; ++j) {{
        y += {p}_C[i][j] * state->x[j];
    }}
    return y;
}}

void {p}_step({p}_state *state, double force, double road_velocity)
{{
    double next[4];
    int i, j;
    for (i = 0; i < 4; ++i) {{
        double sum = 0.0;
        for (j = 0; j < 4; ++j) {{
            sum += {p}_Phi[i][j] * state->x[j];
        }}
        next[i] = sum + ({p}_Gu[i] * force + {p}_Gw[i] * road_velocity);
    }}
    for (i = 0; i < 4; ++i) {{
        state->x[i] = next[i];
    }}
}}
"""
    return {f"{ident}.h": header, f"{ident}.c": source}, D


def _plant_model(car: QuarterCar, dt: float, ident: str, D) -> _Model:
    P = ident.upper()
    units = {"kg": ("ms", "mu"), "N/m": ("ks", "kt"), "N.s/m": ("cs", "ct"), "m": ("z_max",),
             "m/s^2": ("g",)}
    unit_of = {k: u for u, keys in units.items() for k in keys}
    inputs = tuple(_Variable(n, signal(n).unit, f"{signal(n).description}, held over the step")
                   for n in PLANT_INPUTS)
    outputs = tuple(
        _Variable(n, None if signal(n).unit == "1" else signal(n).unit,
                  f"{signal(n).description}, at t_k", f"{ident}_output(&inst->model, {i}, "
                  "inst->u[0])", (0,) if D[i] != 0.0 else ())
        for i, n in enumerate(PLANT_OUTPUTS))
    params = (_Parameter("sample_time", f"{P}_DT", "s", "sample time of the model"),
              *(_Parameter(k, f"{P}_{k.upper()}", unit_of.get(k), f"vehicle parameter {k}")
                for k in car.to_dict()))
    return _Model(
        ident, dt, f"suspensim quarter car sampled at {dt!r} s: force and road velocity in, "
        "state, body acceleration, SWSc, DTLc out",
        f"""Value references: 0 the force, 1 the road velocity, 2..{1 + len(PLANT_OUTPUTS)} the
 * outputs ({", ".join(PLANT_OUTPUTS)}), then the sample time and the vehicle parameters.
 *
 * Timing: the outputs at t_k are those of x[k] with the force input acting (the body
 * acceleration depends on it directly); fmi2DoStep(t_k, h) advances to x[k+1] with the
 * force and road velocity set at t_k held over the step.""",
        inputs, outputs, params, "", f"{ident}_step(&inst->model, inst->u[0], inst->u[1]);",
        "only the force and the road velocity can be set")


def plant_fmu_files(car: QuarterCar = PAPER_VEHICLE, *, model_identifier: str = "car",
                    dt: float = 1e-3, date: str | None = None) -> dict[str, str]:
    """The text members of a source FMU of the quarter car sampled at ``dt``.

    The plant the simulator runs (the exact zero-order hold of eq. 2, ideal actuator, no
    sensor noise), so that a law FMU can be checked against it in any importer. Inputs
    ``force`` (N) and ``road_velocity`` (m/s, ``zr'``), held over the step; outputs
    :data:`PLANT_OUTPUTS` at each sample; the vehicle's parameters as calculated
    parameters; the step fixed at ``dt``. The road enters as its velocity because the
    simulator's road is linear between samples: a height profile ``zr[k]`` gives
    ``w[k] = (zr[k+1] - zr[k]) / dt``.
    """
    if not isinstance(car, QuarterCar):
        raise SuspensionError(f"car must be a QuarterCar; got {car!r}", argument="car")
    dt = check_positive("dt", dt)
    ident = _check_identifier(model_identifier)
    date = _check_date(date)
    sources, D = _plant_sources(car, dt, ident, date)
    return _files(_plant_model(car, dt, ident, D), sources, date)


def _check_fmu_path(out) -> Path:
    path = Path(out)
    if not str(out).strip() or path.suffix != ".fmu" or not path.stem:
        raise SuspensionError(f"out must be a file name ending in .fmu; got {str(out)!r}",
                              argument="out")
    parent = path.parent
    if not parent.is_dir():
        raise SuspensionError(f"out {str(out)!r}: the folder {str(parent)!r} does not exist",
                              argument="out")
    if path.is_dir() or not os.access(parent, os.W_OK) or (
            path.exists() and not os.access(path, os.W_OK)):
        raise SuspensionError(f"out {str(out)!r} cannot be written", argument="out")
    return path


def _compile(build: Path, ident: str, compiler: str) -> tuple[str | None, str]:
    """Compile ``<ident>_fmi2.c`` into the platform's binary; (member, note)."""
    fmpy = optional_import("fmpy", "fmu", "the FMU export")
    platform, ext = fmpy.platform, fmpy.sharedLibraryExtension
    if platform not in ("linux64", "darwin64", "linux32"):
        return None, (f"no binary: this platform ({platform}) is built from the sources "
                      "by the importer")
    cc = shutil.which(compiler)
    if cc is None:
        return None, (f"no binary: no C compiler {compiler!r} found; a source FMU, which "
                      "an importer builds from sources/")
    member = f"binaries/{platform}/{ident}{ext}"
    target = build / member
    target.parent.mkdir(parents=True)
    run = subprocess.run([cc, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra",
                          "-I", str(build / "sources"), "-o", str(target),
                          str(build / "sources" / f"{ident}_fmi2.c")],
                         capture_output=True, text=True, timeout=300)
    if run.returncode != 0:
        first = (run.stderr.strip().splitlines() or ["(no message)"])[0]
        raise SuspensionError(f"the C compiler {compiler!r} failed on the FMU's sources: "
                              f"{first}")
    return member, ""


def write_fmu(
    controller: Controller,
    out,
    *,
    model_identifier: str | None = None,
    binary: bool = True,
    compiler: str | None = None,
    **options,
) -> FMUExport:
    """Write the FMI 2.0 co-simulation FMU of ``controller`` to ``out`` (``*.fmu``).

    The archive holds :func:`fmu_files` and, with ``binary``, the law compiled for this
    platform by the system C compiler (``binaries/linux64/<id>.so``); without a compiler
    it is a source FMU and :attr:`FMUExport.note` says so.

    Parameters
    ----------
    controller : Controller
    out : path
        The FMU file; its folder must exist.
    model_identifier : str, optional
        Default: the file name without ``.fmu``.
    binary : bool
        Compile the binary (default) or write a source FMU only.
    compiler : str, optional
        The C compiler; default ``$CC`` or ``cc``.
    **options
        ``car``, ``dt``, ``precision``, ``date`` of :func:`fmu_files`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from suspensim import FSLQR, PAPER_VEHICLE
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     done = write_fmu(FSLQR.designed(PAPER_VEHICLE), pathlib.Path(tmp) / "law.fmu",
    ...                      binary=False, date="2024-01-01")
    >>> done.inputs, done.outputs
    (('suspension_travel', 'sprung_acceleration'), ('force',))
    """
    path, ident = _path_and_identifier(out, model_identifier)
    return _write(fmu_files(controller, model_identifier=ident, **options), path, ident,
                  binary, compiler)


def write_plant_fmu(car: QuarterCar, out, *, model_identifier: str | None = None,
                    binary: bool = True, compiler: str | None = None, **options) -> FMUExport:
    """Write :func:`plant_fmu_files` (``dt``, ``date``) to ``out``, as :func:`write_fmu` does."""
    path, ident = _path_and_identifier(out, model_identifier)
    return _write(plant_fmu_files(car, model_identifier=ident, **options), path, ident,
                  binary, compiler)


def _path_and_identifier(out, model_identifier) -> tuple[Path, str]:
    path = _check_fmu_path(out)
    ident = path.stem if model_identifier is None else model_identifier
    if model_identifier is None and not _IDENTIFIER.fullmatch(ident):
        raise SuspensionError(
            f"out {str(out)!r}: the file name without .fmu is the FMU's model identifier, "
            "a C identifier of 1-31 letters, digits and underscores not starting with a "
            f"digit; got {ident!r}: rename the file or give model_identifier",
            argument="out")
    return path, ident


def _write(files: dict[str, str], path: Path, ident: str, binary: bool,
           compiler: str | None) -> FMUExport:
    root = ET.fromstring(files["modelDescription.xml"])
    causal = {c: tuple(v.get("name") for v in root.iter("ScalarVariable")
                       if v.get("causality") == c) for c in ("input", "output")}
    member, note = None, "a source FMU: no binary was asked for"
    with tempfile.TemporaryDirectory() as tmp:
        build = Path(tmp)
        for name, text in files.items():
            (build / name).parent.mkdir(parents=True, exist_ok=True)
            (build / name).write_text(text, encoding="utf-8")
        if binary:
            member, note = _compile(build, ident, compiler or os.environ.get("CC", "cc"))
        members = sorted(files) + ([member] if member else [])
        try:
            with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
                for name in members:
                    # a fixed date: the same model gives the same archive
                    info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
                    info.compress_type = zipfile.ZIP_DEFLATED
                    info.external_attr = 0o644 << 16
                    zf.writestr(info, (build / name).read_bytes())
        except OSError as exc:
            raise SuspensionError(f"out {str(path)!r} cannot be written: {exc.strerror}",
                                  argument="out") from None
    return FMUExport(path, ident, root.get("guid"), causal["input"], causal["output"],
                     member, note)
