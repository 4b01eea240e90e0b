"""The SSP of the closed loop, target/fmu/Planar2RLoop.ssp (written by fmu-build/src/ssp.rs):
valid SSP 1.0, consistent with the two FMUs it packs, and run by the SSP loaders of libcosim,
FMPy and Ecos, each compared with the scripted loop it must reproduce (docs/masters.md, "SSP").

- Validity: SystemStructure.ssd and resources/controller.ssv against the SSP 1.0 schemas that
  FMPy ships (lxml, XML Schema 1.0).
- libcosim (`CosimExecution.from_ssp_file`, step from the package's OSP annotation): its record
  equals `masters.run_libcosim(20, 0.01)` in every field, bit for bit.
- FMPy (`fmpy.ssp.simulate_ssp`): it never applies the SSD's parameter bindings, so the test
  passes it the package's parameter set under hierarchical names. It couples Jacobi-style with
  every connector at 0 before the first step and no exchange at initialization, so the
  controller's first sample sees y = 0; its result equals `fmpy_ssp_loop`, which couples that
  way, bit for bit. Because of that first sample it loses the arm, and the same loop with the
  plant's outputs moved at initialization (as cosim.py, libcosim and Ecos do) holds it.
- Ecos (`EcosSimulation(ssp_path=...)`, parameter set by its name): equals `masters.run_ecos`.
"""
import zipfile
from pathlib import Path

import fmpy
import fmpy.ssp
import numpy as np
import pytest
from lxml import etree

import masters
from cosim import CONTROLLER_FMU, FMU_DIR, PLANT_FMU, Slave, hold_reference

SSP = FMU_DIR / "Planar2RLoop.ssp"
SCHEMAS = Path(fmpy.ssp.__file__).parent / "schema"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
HOLD_TOLERANCE = 1e-3    # m: after the switch to control the held arm stays this close to x0


class Package:
    """The SSP's XML: the SSD, the controller's parameter set, the experiment."""

    def __init__(self, path):
        if not path.is_file():
            pytest.fail(f"{path} is missing: build the FMUs with `cargo run -p fmu-build` first", pytrace=False)
        with zipfile.ZipFile(path) as z:
            self.names = z.namelist()
            self.ssd = etree.fromstring(z.read("SystemStructure.ssd"))
            binding = self.ssd.find("ssd:System/ssd:Elements/ssd:Component[@name='controller']/ssd:ParameterBindings/"
                                    "ssd:ParameterBinding", NS)
            self.ssv_name = binding.get("source")
            self.ssv = etree.fromstring(z.read(self.ssv_name))
            self.fmus = {c.get("name"): z.read(c.get("source"))
                         for c in self.ssd.iterfind("ssd:System/ssd:Elements/ssd:Component", NS)}
        experiment = self.ssd.find("ssd:DefaultExperiment", NS)
        self.stop_time = float(experiment.get("stopTime"))
        self.step = float(experiment.find(".//osp:FixedStepAlgorithm", NS).get("baseStepSize"))
        self.n = int(round(self.stop_time / self.step))
        self.set_name = self.ssv.get("name")
        self.parameters = {p.get("name"): float(p.find("ssv:Real", NS).get("value"))
                           for p in self.ssv.iterfind("ssv:Parameters/ssv:Parameter", NS)}

    def components(self, with_type=False):
        """{instance: {connector name: kind, or (kind, type) with_type}} in SSD order."""
        def describe(k):
            return (k.get("kind"), etree.QName(k[0]).localname) if with_type else k.get("kind")
        return {c.get("name"): {k.get("name"): describe(k) for k in c.iterfind("ssd:Connectors/ssd:Connector", NS)}
                for c in self.ssd.iterfind("ssd:System/ssd:Elements/ssd:Component", NS)}

    def connections(self):
        return [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
                for c in self.ssd.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)]

    def reference(self):
        return np.array([self.parameters[f"r[{k}]"] for k in range(1, 7)])


@pytest.fixture(scope="module")
def package(controller_fmu, plant_fmu):
    return Package(SSP)


def test_ssd_and_ssv_are_valid_ssp_1_0(package):
    for doc, xsd in ((package.ssd, "SystemStructureDescription.xsd"),
                     (package.ssv, "SystemStructureParameterValues.xsd")):
        schema = etree.XMLSchema(file=str(SCHEMAS / xsd))
        assert schema.validate(doc), (xsd, [str(e) for e in schema.error_log])


def test_the_package_holds_the_loop_of_the_two_fmus(package, controller_fmu, plant_fmu):
    fmus = {"controller": controller_fmu, "plant": plant_fmu}
    assert package.fmus == {"controller": CONTROLLER_FMU.read_bytes(), "plant": PLANT_FMU.read_bytes()}
    for name, connectors in package.components(with_type=True).items():
        variables = fmus[name].vars
        for connector, kind_and_type in connectors.items():
            assert (variables[connector].causality, variables[connector].type) == kind_and_type, (name, connector)
        outputs = {v.name for v in fmus[name].md.modelVariables if v.causality == "output"}
        assert outputs <= connectors.keys(), f"{name}: every output has a connector"
    conn = package.connections()
    expected = [("plant", v, "controller", v) for v in masters.vector("y", 6) + masters.vector("tau_g", 2)
                + masters.vector("f", 2)]
    expected += [("controller", f"tau_opt[{k}]", "plant", f"tau[{k}]") for k in (1, 2)]
    assert conn == expected
    # Every controller input is connected or set by the parameter set (the reference r).
    inputs = {v.name for v in controller_fmu.md.modelVariables if v.causality == "input"}
    assert inputs == {c[3] for c in conn if c[2] == "controller"} | set(masters.vector("r", 6))
    assert package.parameters.keys() == {"sample_time"} | set(masters.vector("r", 6))
    assert package.parameters["sample_time"] == package.step == 0.01 and package.stop_time == 20.0
    # r holds the plant's end-effector at t = 0, exactly, at rest.
    x0 = masters.start_position(PLANT_FMU, {})
    assert np.array_equal(package.reference(), np.concatenate([x0, np.zeros(4)]))


def holds_the_arm(tracking_error, mode):
    """Largest tracking error from the switch to control on (must be below HOLD_TOLERANCE)."""
    switched = np.flatnonzero(np.asarray(mode) != 0)
    assert switched.size, "the controller never left the excitation"
    return float(np.max(np.asarray(tracking_error)[switched[0]:]))


# ---------------------------------------------------------------- libcosim
def run_libcosim_ssp(package):
    """The SSP in libcosim (step from the package's annotation), recorded as masters.run_libcosim
    records its scripted loop."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    variables = {"controller": masters.model_variables(CONTROLLER_FMU), "plant": masters.model_variables(PLANT_FMU)}
    kinds = {"Real": CosimVariableType.REAL, "Integer": CosimVariableType.INTEGER}
    log_output_level(CosimLogLevel.WARNING)
    with masters.captured_stdout():
        execution = CosimExecution.from_ssp_file(str(SSP))
        index = {name: execution.slave_index_from_instance_name(name) for name in variables}
        observer = CosimObserver.create_time_series(buffer_size=package.n + 1)
        execution.add_observer(observer)
        for inst, var, ty in masters.observed():
            observer.start_time_series(index[inst], variables[inst][var][0], kinds[ty])
        assert execution.step(package.n), "libcosim: a step failed"
        assert execution.status().current_time == round(package.stop_time * 1e9)
        samples = {}
        for inst, var, ty in masters.observed():
            values, _, times = masters._libcosim_samples(observer, index[inst], variables[inst][var][0], ty,
                                                          package.n + 1)
            samples[(inst, var)], samples["t"] = values, times / 1e9
        del execution
    return masters._record(samples, package.n, hold_reference(package.reference()[:2]), torque_read_after_step=True)


def test_libcosim_runs_the_ssp_as_the_scripted_loop(package):
    rec = run_libcosim_ssp(package)
    scripted = masters.run_libcosim(package.stop_time, package.step)
    assert scripted["failure"] is None
    for key, value in rec.items():
        assert np.array_equal(value, scripted[key]), key
    assert holds_the_arm(rec["tracking_error"], rec["mode"]) < HOLD_TOLERANCE


# ---------------------------------------------------------------- FMPy
def fmpy_ssp_loop(package, initial_exchange=False):
    """The loop of fmpy.ssp.simulate_ssp (FMPy 0.3.32, fmpy/ssp/simulation.py), on FMPy's API:
    each component instantiated, setupExperiment, its parameters set, initialization mode entered
    and left; every connector value 0. Then at t = 0, t += step while t < stop time: per component
    in SSD order, its input connectors set from their values, doStep(t, step), its output
    connectors read; then the values moved along the connections; one row per step (t, then
    every connector). `initial_exchange`: the plant's outputs moved along the connections before
    the first step (what simulate_ssp does not do)."""
    components = package.components()
    slaves = {"controller": Slave(CONTROLLER_FMU, "controller", package.parameters), "plant": Slave(PLANT_FMU, "plant")}
    try:
        for s in slaves.values():
            s.fmu.enterInitializationMode()
            s.fmu.exitInitializationMode()

        def read(name, connector):
            s = slaves[name]
            vr = [s.vr[connector]]
            return {"Real": s.fmu.getReal, "Integer": s.fmu.getInteger, "Boolean": s.fmu.getBoolean}[s.types[connector]](vr)[0]

        values = {(name, k): 0.0 for name, connectors in components.items() for k in connectors}
        if initial_exchange:
            for a, b, c, d in package.connections():
                if a == "plant":
                    values[(c, d)] = read(a, b)
        rows, t = [], 0.0
        while t < package.stop_time:
            for name, connectors in components.items():
                s = slaves[name]
                for k, kind in connectors.items():
                    if kind == "input":
                        s.fmu.setReal([s.vr[k]], [values[(name, k)]])
                s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=package.step)
                for k, kind in connectors.items():
                    if kind == "output":
                        values[(name, k)] = read(name, k)
            for a, b, c, d in package.connections():
                values[(c, d)] = values[(a, b)]
            rows.append([t] + list(values.values()))
            t += package.step
    finally:
        for s in slaves.values():
            s.close()
    names = ["time"] + [f"{name}.{k}" for name, k in values]
    return {name: column for name, column in zip(names, np.array(rows).T)}


def test_fmpy_runs_the_ssp_as_its_jacobi_loop(package):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv

    # simulate_ssp reads the SSD's bindings but applies only the set it is given, matching
    # "<component>.<variable>" names: the package's own set under those names.
    parameter_set = read_ssv(str(SSP), resource=package.ssv_name)
    for p in parameter_set.parameters:
        p.name = f"controller.{p.name}"
    result = simulate_ssp(str(SSP), stop_time=package.stop_time, step_size=package.step, parameter_set=parameter_set)
    loop = fmpy_ssp_loop(package)
    assert list(result.dtype.names) == list(loop), "the columns: time, then every connector"
    assert len(result) == package.n
    for name, column in loop.items():
        assert np.array_equal(result[name].astype(float), column), name
    # The controller's first sample saw y = 0 (q = 0) and the arm is lost after the switch; with
    # the plant's outputs moved at initialization the same loop holds it.
    assert holds_the_arm(loop["controller.tracking_error"], loop["controller.mode"]) > 1.0
    exchanged = fmpy_ssp_loop(package, initial_exchange=True)
    assert holds_the_arm(exchanged["controller.tracking_error"], exchanged["controller.mode"]) < HOLD_TOLERANCE


# ---------------------------------------------------------------- Ecos
def test_ecos_runs_the_ssp_as_the_scripted_loop(package):
    from ecospy import EcosSimulation

    names = [("plant", v) for v in masters.vector("y", 6) + masters.vector("tau", 2)] + [("controller", "tracking_error")]
    rows = []
    with masters.captured_stdout():
        sim = EcosSimulation(ssp_path=str(SSP), step_size=package.step)
        assert sim.init(parameter_set=package.set_name)
        for k in range(package.n):
            rows.append([sim.get_time()] + [sim.get_real(f"{inst}::{var}") for inst, var in names])
            sim.step()
        sim.terminate()
        sim.free()
    rows = np.array(rows)
    scripted = masters.run_ecos(package.stop_time, package.step)
    assert np.array_equal(rows[:, 0], scripted["t"])
    assert np.array_equal(rows[:, 1:7], scripted["y"])
    assert np.array_equal(rows[:, 7:9], scripted["tau"])
    assert np.array_equal(rows[:, 9], scripted["tracking_error"])
    assert holds_the_arm(rows[:, 9], scripted["mode"]) < HOLD_TOLERANCE
