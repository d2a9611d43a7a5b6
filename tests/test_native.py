"""Compiled CasADi functions: machine code from the C source, cached, equal to the VM's."""

import dataclasses
import math
import os
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics.compiled import Compiled, Vectorized, native


def _function() -> ca.Function:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    z = x
    for _ in range(6):  # a few Newton steps of z^3 = y, as the slow control unrolls its solve
        z = z - (z**3 - y) / (3 * z**2)
    return ca.Function("cube_root", [x, y], [ca.vertcat(z, ca.sin(x) * ca.exp(-y))])


def test_native_is_the_virtual_machine_in_c(tmp_path):
    fn = _function()
    compiled = native(fn, tmp_path)
    if compiled is fn:
        pytest.skip("no C compiler")
    (library,) = tmp_path.glob("*.so")
    rng = np.random.default_rng(1)
    x, y = rng.uniform(0.5, 3.0, 200), rng.uniform(0.1, 20.0, 200)
    vm, c = Compiled(fn.map(200)), Compiled(compiled.map(200))
    assert np.array_equal(vm.first(x, y), c.first(x, y))
    stamp = library.stat().st_mtime_ns
    again = native(_function(), tmp_path)  # a later process: the same library, not rebuilt
    assert again is not fn and [p.name for p in tmp_path.glob("*.so")] == [library.name]
    assert library.stat().st_mtime_ns == stamp
    # beside it only its lock file: no partial library left over
    assert sorted(p.name for p in tmp_path.iterdir()) == [library.stem + ".lock", library.name]


def test_a_chunked_map_in_the_library_is_the_map_of_points(tmp_path):
    """Vectorized with ``chunk``: the library's map of 8 points, mapped over the chunks,
    gives the scalar function's values at each point, bit for bit."""
    fn = _function()
    chunked = native(fn.map("cube_root_8", "serial", 8, [], []), tmp_path)
    if chunked is fn:
        pytest.skip("no C compiler")
    point, eight = Vectorized(native(fn, tmp_path)), Vectorized(chunked, chunk=8)
    rng = np.random.default_rng(2)
    x, y = rng.uniform(0.5, 3.0, 40), rng.uniform(0.1, 20.0, 40)
    inputs = eight.inputs(40)
    inputs[0], inputs[1] = x, y
    assert np.array_equal(eight.evaluate(40), point(x, y))
    # a call pads to a multiple of 8 and drops the padding's outputs
    assert np.array_equal(eight(x[:13], y[:13]), point(x[:13], y[:13]))
    assert np.array_equal(eight(x[3], y[3]), point(x[3], y[3]))
    with pytest.raises(ValueError, match="multiple of 8"):
        eight.inputs(12)


def test_a_library_asked_for_at_once_is_compiled_once(tmp_path, monkeypatch):
    """Two callers needing the same library at the same time: the second waits for the first
    one's compilation and loads its library instead of compiling it again."""
    import shutil
    import threading

    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    log = tmp_path / "compilations"
    wrapper = tmp_path / "cc-logged"
    # a slow compiler, so that the second caller arrives while the first one compiles
    wrapper.write_text(f'#!/bin/sh\necho "$@" >> {log}\nsleep 1\nexec {cc} "$@"\n')
    wrapper.chmod(0o755)
    monkeypatch.setenv("CC", str(wrapper))
    where = tmp_path / "native"
    found: list[ca.Function] = []
    callers = [threading.Thread(target=lambda: found.append(native(_function(), where)))
               for _ in range(2)]
    for caller in callers:
        caller.start()
    for caller in callers:
        caller.join()
    assert len(log.read_text().splitlines()) == 1
    assert len(found) == 2 and all(isinstance(f, ca.Function) for f in found)
    assert len(list(where.glob("*.so"))) == 1
    x, y = 1.7, 3.0
    assert [float(v) for v in found[0](x, y)[0].full().ravel()] == \
        [float(v) for v in found[1](x, y)[0].full().ravel()] == \
        [float(v) for v in _function()(x, y)[0].full().ravel()]


def test_native_without_directory_or_compiler_is_the_function(tmp_path, monkeypatch):
    fn = _function()
    assert native(fn, None) is fn
    monkeypatch.setenv("CC", "no-such-compiler-here")
    assert native(fn, tmp_path) is fn
    assert not any(tmp_path.iterdir())


def test_slow_control_in_c_is_the_slow_control_in_the_vm(paper_case, paper_model, tmp_path,
                                                          monkeypatch):
    from ssto_cli.reduced import cache, slow

    model, cons = paper_model, paper_case.constraints
    v = 12.0 * float(model.atmosphere.speed_of_sound(32e3))
    energy = float(model.specific_energy(v, model.earth_radius + 32e3))
    found = {}
    monkeypatch.delenv(cache.NATIVE_ENV, raising=False)
    for where in ("off", str(tmp_path)):
        monkeypatch.setenv(cache.CACHE_ENV, where)
        slow._COMPILED.clear()
        found[where] = slow.slow_control(model, cons, energy, 1.0e5, (10e3, 100e3))
    slow._COMPILED.clear()
    vm, c = found.values()
    assert vm == c and vm.flight == c.flight
    if any(tmp_path.iterdir()):
        assert [p.name for p in (tmp_path / "native").iterdir()][0].startswith("slow_eq21")


def test_slow_control_library_is_found_by_the_models_digest(paper_case, paper_model,
                                                           tmp_path, monkeypatch):
    """A later process loads the compiled Eq. (21) by the model's digest, without building
    its expressions; another model's digest names another library."""
    from ssto_cli.reduced import cache, slow

    monkeypatch.delenv(cache.NATIVE_ENV, raising=False)
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    slow._COMPILED.clear()
    first = slow._compiled_objective(paper_model)
    if not any((tmp_path / "native").glob("slow_eq21-*.so")):
        slow._COMPILED.clear()
        pytest.skip("no C compiler")
    slow._COMPILED.clear()

    def not_built(*args):
        raise AssertionError("built again")

    monkeypatch.setattr(slow, "_built_objective", not_built)
    again = slow._compiled_objective(paper_model)
    slow._COMPILED.clear()
    x = np.array([[30e3, 35e3], [-5.8e7, -5.8e7], [1.0e5, 1.0e5], [1.0, 1.0], [0.0, 0.0],
                  [1.0, 1.0]])
    limits = np.repeat(slow._limits(paper_case.constraints), 2, axis=1)
    assert np.array_equal(first(*x, *limits), again(*x, *limits), equal_nan=True)
    assert slow._model_digest(paper_model) == slow._model_digest(paper_model)
    other = AscentModel(dataclasses.replace(paper_model.vehicle, dry_mass=1.01
                                            * paper_model.vehicle.dry_mass),
                        paper_model.atmosphere)
    assert slow._model_digest(other) != slow._model_digest(paper_model)


def test_call_is_first_and_a_bound_input_is_kept():
    x, y, p = ca.SX.sym("x"), ca.SX.sym("y", 2), ca.SX.sym("p", 3)
    fn = ca.Function("f", [x, y, p], [ca.vertcat(x * p[0] + y[0], y[1] * p[2] - p[1])])
    free = Compiled(fn)
    bound = Compiled(fn, bound=(2.0, 3.0, 4.0))
    assert free.call(1.5, 0.25, -1.0, 2.0, 3.0, 4.0) == tuple(
        free.first(1.5, (0.25, -1.0), (2.0, 3.0, 4.0)))
    assert bound.call(1.5, 0.25, -1.0) == (1.5 * 2.0 + 0.25, -1.0 * 4.0 - 3.0)
    assert bound.call(0.0, 0.0, 1.0) == (0.0, 1.0)  # the bound values stay


def test_flown_functions_with_the_draws_as_an_input_are_the_flown_model(paper_model):
    """A campaign run's flown model: its functions, built once with the run's numbers as
    an input (and in machine code), give the values of the same functions built on it.

    The machine code is the test run's kept libraries (``SSTO_NATIVE_DIR``, named by what
    they are built from): compiled in a cold run, loaded in a warm one, as a campaign does."""
    from ssto_cli.guidance.fast import OutputModels
    from ssto_cli.guidance.simulate import CompiledDynamics
    from ssto_cli.model.dispersion import flown_parameters, perturbed_model
    from ssto_cli.model.uncertainty import PROFILE_GRID

    model = paper_model
    rng = np.random.default_rng(3)
    y = (1500.0, 0.01, model.earth_radius + 25e3, 1.2e5)
    u = (0.05, 0.9, 0.1)
    for _ in range(2):  # two runs: the second reuses the functions with its own numbers
        draws = {"aerodynamics.lift": 0.03 * rng.standard_normal(),
                 "aerodynamics.drag": 0.05 * rng.standard_normal(),
                 "propulsion.scramjet.thrust": 0.02 * rng.standard_normal(),
                 "propulsion.ramjet.specific_impulse": 0.01 * rng.standard_normal(),
                 "propulsion.rocket.thrust": 0.01 * rng.standard_normal()}
        profiles = {"density": 0.05 * rng.standard_normal(PROFILE_GRID.size),
                    "temperature": 0.02 * rng.standard_normal(PROFILE_GRID.size)}
        flown = perturbed_model(model, draws, profiles)
        assert flown_parameters(flown) is not None and flown_parameters(model) is None
        for where in (None, Path(os.environ["SSTO_NATIVE_DIR"])):
            dyn = CompiledDynamics(flown, where)
            out = OutputModels(flown, where)
            for mode in (0, 1):
                x, uu = ca.SX.sym("x", 4), ca.SX.sym("u", 3)
                rates = ca.Function("r", [x, uu], [ca.vertcat(*flown.rates(
                    x[0], x[1], x[2], x[3], uu[0], uu[1], uu[2], mode))])
                assert np.allclose(dyn.rates(mode).call(*y, *u),
                                   np.asarray(rates(y, u)).ravel(), rtol=1e-13, atol=0)
                step = dyn.step(mode).call(*y, *u, 0.1)
                assert step[5] == dyn.mach.call(*step[:4])[0]
                # the air data and the axial load at the step's end, read by the next update
                y1 = step[:4]
                fresh = OutputModels(flown, where)
                e1 = float(flown.specific_energy(y1[0], y1[2]))
                assert np.allclose(step[6:12], fresh.atmosphere(y1[2], e1), rtol=1e-12, atol=0)
                assert math.isclose(step[12], fresh.flown_axial_load(
                    y1[0], y1[2], y1[3], u[0], mode, u[1], u[2]), rel_tol=1e-12)
                v, r, m, alpha = y[0], y[2], y[3], 0.05
                fc = flown.flight_condition(v, r)
                thrust, _ = flown.propulsion(fc, 0.9, 0.1, mode)
                lift, drag = flown.aerodynamic_forces(fc, alpha)
                axial, _ = flown.load_factors(thrust, lift, drag, alpha, m)
                assert math.isclose(out.flown_axial_load(v, r, m, alpha, mode, 0.9, 0.1),
                                    float(axial), rel_tol=1e-12)
            energy = float(flown.specific_energy(y[0], y[2]))
            q = out.evaluate("dynamic_pressure", y[2], energy, y[3])
            rho = float(flown.atmosphere.density(y[2] - flown.earth_radius))
            assert math.isclose(q.value, rho * (energy + flown.mu / y[2]), rel_tol=1e-12)


def test_sigma_at_is_numpys_interp():
    from ssto_cli.model.uncertainty import AltitudeProfile

    p = AltitudeProfile((0.0, 10e3, 30e3, 90e3), (0.015, 0.01, 0.05, 0.15))
    xs = np.concatenate([np.random.default_rng(0).uniform(-2e4, 1.2e5, 2000),
                         [0.0, 10e3, 30e3, 90e3, 9e4 + 1e-9, -np.inf, np.inf]])
    assert all(p.sigma_at(float(x)) == float(p.sigma(float(x))) for x in xs)
    assert AltitudeProfile((0.0,), (0.03,)).sigma_at(5.0) == 0.03


def _tabled_function(n: int = 2000) -> tuple[ca.Function, np.ndarray]:
    """An MX function with one constant table of ``n`` entries in its C source, of every kind
    of value: NaN, infinities, zero, subnormals, the largest double, 17-digit values (not -0.0,
    which CasADi's C source writes as ``0.``, literal or not)."""
    rng = np.random.default_rng(7)
    values = rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n)
    values[:8] = [np.nan, np.inf, -np.inf, 0.0, -5e-324, 2.2e-308, np.finfo(float).max, 0.1]
    x = ca.MX.sym("x", n)
    return ca.Function("tabled", [x], [x * ca.DM(values)]), values


def test_a_large_table_goes_in_as_its_bytes_and_keeps_every_value(tmp_path, monkeypatch):
    """The constant tables of the C source compiled from their bytes (not as literals):
    the library's values are CasADi's virtual machine's bit for bit, NaN and infinity too."""
    import shutil

    from ssto_cli.numerics import compiled as module

    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    fn, values = _tabled_function()
    gen = ca.CodeGenerator("tabled.c", {"with_header": False})
    gen.add(fn)
    gen.generate(str(tmp_path) + "/")
    source = (tmp_path / "tabled.c").read_text()
    tabled = module._tables_as_bytes(source, tmp_path)
    assert tabled is not None and "casadi_nan" in source
    assert "casadi_c0[2000] =" in source and "casadi_c0[2000] =" not in tabled
    assert ".incbin" in tabled
    (data,) = tmp_path.glob("*.bin")
    assert np.array_equal(np.fromfile(data).view(np.int64), values.view(np.int64))
    # a table holding anything but numbers (or a float build) is left to the compiler
    assert module._tables_as_bytes(source.replace("casadi_inf,", "2*casadi_inf,", 1),
                                   tmp_path) is None
    assert module._tables_as_bytes(source.replace("casadi_real double", "casadi_real float"),
                                   tmp_path) is None
    compilers = []
    real_run = module.subprocess.run
    monkeypatch.setattr(module.subprocess, "run",
                        lambda cmd, **kw: (compilers.append(cmd), real_run(cmd, **kw))[1])
    compiled = native(fn, tmp_path / "native")
    assert compiled is not fn
    assert [Path(cmd[-4]).name for cmd in compilers] == ["tabled_tables.c"]
    x = np.random.default_rng(3).uniform(-2.0, 2.0, values.size)
    vm = np.array(fn(x)).ravel()
    assert np.array_equal(np.array(compiled(x)).ravel().view(np.int64), vm.view(np.int64))


def test_guidance_functions_are_the_splines_cell_polynomials_whatever_was_built_first(
        paper_case):
    """The guidance's functions write the model's splines as their cell polynomials (to
    rounding the bspline nodes' values), the level-flight Newton solve inside them too: the
    same function whether the model's numpy solve (the lift table's bspline nodes) was built
    before or not. A tabulated C_L, so that the solve has splines."""
    import dataclasses

    from ssto_cli.guidance.fast import LiftInverter
    from ssto_cli.model.atmosphere import standard_atmosphere
    from ssto_cli.model.dynamics import AscentModel
    from ssto_cli.model.vehicle.aero import TabulatedAero

    aero = paper_case.vehicle.aero
    mach, alpha = np.linspace(2.0, 26.0, 13), np.linspace(aero.alpha_min, aero.alpha_max, 9)
    grid_m, grid_a = np.meshgrid(mach, alpha, indexing="ij")
    table = TabulatedAero.from_grid(mach, alpha, aero.lift_coefficient(grid_m, grid_a),
                                    aero.drag_coefficient(grid_m, grid_a))
    vehicle = dataclasses.replace(paper_case.vehicle, aero=table)
    models = [AscentModel(vehicle, standard_atmosphere()) for _ in range(3)]
    v, r = 1800.0, models[0].earth_radius + 25e3
    energy = float(models[0].specific_energy(v, r))
    models[0].level_alpha(np.array([energy]), np.array([1.1e5]), np.array([r]), 1.0, 0.0, 1)
    nodes = models[2]  # the same solve with the bspline nodes: the splines' values to rounding
    x, cmd = ca.SX.sym("x", 2), ca.SX.sym("L")
    fc = nodes.flight_condition(x[0], x[1])
    thrust, _ = nodes.propulsion(fc, 1.0, 0.0, 1)
    by_node = ca.Function("a", [x, cmd], [nodes.alpha_for_normal_force(fc, thrust, cmd)])
    inverters = [LiftInverter(m) for m in models[:2]]
    for lift in (2e5, 8e5, 1.5e6):
        first, second = (inv(v, r, lift, 1, 1.0, 0.0) for inv in inverters)
        assert first == second
        assert math.isclose(first[0], float(by_node([v, r], lift)), rel_tol=1e-12)
    first, second = (inv._fn[1].function for inv in inverters)
    assert first.n_instructions() == second.n_instructions()


def _point_function(drag: float = 0.1) -> ca.Function:
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
    f = ca.vertcat(x[1], ca.sin(x[0]) * u[0] - drag * x[1] ** 2)
    return ca.Function("toy_all", [x, u], [f, ca.exp(u[0]) * x[0], x[1] ** 2 + u[0] ** 2])


def test_the_point_derivatives_are_found_by_their_key(tmp_path, monkeypatch):
    """A later process loads the compiled per-point derivatives without building them."""
    from ssto_cli.numerics.compiled import NativeCompiler
    from ssto_cli.ocp import hessian

    fn = _point_function()
    key = hessian.derivatives_key(fn)
    assert key == hessian.derivatives_key(_point_function())  # built again, the same key
    assert hessian.derivatives_key(_point_function(0.2)) != key
    vm_jac, vm_hes = hessian._derivatives(fn)  # CasADi's virtual machine
    compiler = NativeCompiler(tmp_path)
    monkeypatch.setattr(hessian, "_POINT_FUNCTIONS", {})
    hessian.point_functions(fn, compiler)
    if not list(tmp_path.glob("*.so")):
        pytest.skip("no C compiler")
    assert sorted(p.name.split("-")[0] for p in tmp_path.glob("*.so")) == ["toy_all_ph",
                                                                           "toy_all_pj"]
    # as a new process: nothing kept, and the expressions must not be built again
    monkeypatch.setattr(hessian, "_POINT_FUNCTIONS", {})

    def built(*args):
        raise AssertionError("the derivatives were built though their libraries exist")

    monkeypatch.setattr(ca, "hessian", built)
    jac, hes = hessian.point_functions(_point_function(), compiler)
    y, w = np.array([0.3, -1.2, 0.7]), np.array([1.0, -2.0, 0.5, 3.0])
    for a, b in zip(jac(y), vm_jac(y), strict=True):
        assert np.array_equal(np.asarray(a), np.asarray(b))
    assert np.array_equal(np.asarray(hes(y, w)), np.asarray(vm_hes(y, w)))


def test_a_guidance_function_with_cse_is_found_without_eliminating_again(paper_model, tmp_path,
                                                                          monkeypatch):
    """A guidance function with ``cse`` is looked up by its expressions as built: a process
    that finds its library does not eliminate the common subexpressions again (``casadi.cse``
    not called), and gets the values of the function compiled the first time; changed
    expressions are another library."""
    from ssto_cli.guidance import functions

    def build(scale):
        def inner(model):
            x = ca.SX.sym("x", 2)
            shared = ca.sin(x[0]) * ca.exp(x[1])
            return [x], [ca.vertcat(shared + scale * shared ** 2, shared * x[0])]
        return inner

    monkeypatch.setattr(functions, "_BUILT", {})
    first = functions.ModelFunctions(paper_model, tmp_path).function("toy_cse", build(2.0),
                                                                     cse=True)
    assert "External" in str(first.function) and len(list(tmp_path.glob("toy_cse-*.so"))) == 1
    point = (0.3, -0.2)
    expected = first.call(*point)
    virtual = functions.ModelFunctions(paper_model, None).function("toy_cse", build(2.0),
                                                                   cse=True)
    assert virtual.call(*point) == expected

    def no_cse(expression):
        raise AssertionError("eliminated again")

    monkeypatch.setattr(ca, "cse", no_cse)
    monkeypatch.setattr(functions, "_BUILT", {})
    again = functions.ModelFunctions(paper_model, tmp_path).function("toy_cse", build(2.0),
                                                                     cse=True)
    assert "External" in str(again.function) and again.call(*point) == expected
    monkeypatch.setattr(functions, "_BUILT", {})
    with pytest.raises(AssertionError, match="eliminated again"):
        functions.ModelFunctions(paper_model, tmp_path).function("toy_cse", build(3.0),
                                                                 cse=True)


def _toy_builder(model):
    """A guidance function of the model's own: its Mach number at a state (the test's)."""
    x = ca.SX.sym("x", 4)
    return [x], [model.flight_condition(x[0], x[2]).mach]


def test_a_guidance_library_key_changes_with_each_input_it_is_built_from(paper_model,
                                                                          tmp_path):
    """The key a guidance function's library is found by changes with a model datum (an
    engine deck's fitted coefficient, the heating constant), with a case field that enters
    the model (its vehicle's), with the code (a source of the package, the builder, a value
    the builder closes over) and with the function's options; a guidance gain, which is an
    input of the law and enters no function, leaves it."""
    import copy
    import shutil

    import yaml

    from ssto_cli.guidance import functions
    from ssto_cli.io.cases import load_case
    from ssto_cli.model.atmosphere import standard_atmosphere

    def key(model, build=_toy_builder, name="toy_mach", cse=False, derivatives=False):
        return functions.library_key(name, build, cse, derivatives,
                                     functions.model_digest(model))

    base = key(paper_model)
    assert base is not None and base == key(copy.deepcopy(paper_model))
    # model data: a fitted deck coefficient, a constant of the model
    deck = copy.deepcopy(paper_model)
    deck.vehicle.engine._ct[0].coeffs.flat[7] *= 1.0 + 1e-12
    hot = dataclasses.replace(paper_model, heating_constant=paper_model.heating_constant * 1.01)
    # the case: a gain changed (no function reads it), the vehicle's rocket Isp changed
    case = yaml.safe_load((Path(__file__).parents[1] / "configs/paper-tracker.yaml").read_text())
    vehicle_file = Path(__file__).parents[1] / "configs/vehicles/winged-cone.yaml"
    case["vehicle"] = {"file": str(vehicle_file)}

    def model_of(data, name):
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data))
        return AscentModel(load_case(path).case.vehicle, standard_atmosphere())

    as_given = key(model_of(case, "case"))
    gains = copy.deepcopy(case)
    gains["guidance"]["heating"]["omega_n"] = "0.2 rad/s"
    vehicle = yaml.safe_load(vehicle_file.read_text())
    vehicle["rocket"]["specific_impulse"] = "451 s"
    (tmp_path / "isp-451.yaml").write_text(yaml.safe_dump(vehicle))
    other_vehicle = copy.deepcopy(case)
    other_vehicle["vehicle"] = {"file": str(tmp_path / "isp-451.yaml")}
    assert key(model_of(gains, "gains")) == as_given
    # the code: a copy of the package's sources digests as the package; changed, it does not
    same, changed = tmp_path / "same", tmp_path / "changed"
    for root in (same, changed):
        for sub in functions.SOURCES:
            shutil.copytree(Path(functions.__file__).parents[1] / sub, root / sub,
                            ignore=shutil.ignore_patterns("__pycache__"))
    with open(changed / "guidance" / "fast.py", "a") as f:
        f.write("\n# changed\n")
    assert functions.code_digest(same) == functions.code_digest()
    changed_code = functions.code_digest(changed)
    assert changed_code != functions.code_digest()

    def scaled(factor):
        def build(model):
            inputs, outputs = _toy_builder(model)
            return inputs, [factor * outputs[0]]
        return build

    assert as_given == base  # paper.yaml flies the same vehicle file
    keys = [base, key(deck), key(hot), key(model_of(other_vehicle, "vehicle")),
            key(paper_model, build=scaled(2.0)), key(paper_model, build=scaled(3.0)),
            key(paper_model, name="toy_mach_1"), key(paper_model, cse=True),
            key(paper_model, derivatives=True)]
    assert None not in keys and len(set(keys)) == len(keys)
    original = functions.code_digest
    try:
        functions.code_digest = lambda root=None: changed_code
        assert key(paper_model) not in keys
    finally:
        functions.code_digest = original
    # a builder that closes over anything but numbers and strings is not keyed (built)
    assert functions.library_key("toy", lambda m: _toy_builder(paper_model), False, False,
                                 "x") is None


def test_a_found_guidance_library_is_loaded_without_building_and_gives_the_same_values(
        paper_model, tmp_path, monkeypatch):
    """A later process finds the guidance's compiled Mach function by its key: neither the
    expressions are built nor the function serialized, and its values are those of the
    library compiled the first time and of CasADi's virtual machine, bit for bit."""
    from ssto_cli.guidance import functions
    from ssto_cli.guidance.simulate import CompiledDynamics

    monkeypatch.setattr(functions, "_BUILT", {})
    first = CompiledDynamics(paper_model, tmp_path).mach
    if "External" not in str(first.function):
        pytest.skip("no C compiler")
    rng = np.random.default_rng(4)
    states = np.column_stack([rng.uniform(800.0, 6000.0, 50), np.zeros(50),
                              paper_model.earth_radius + rng.uniform(1e4, 6e4, 50),
                              np.full(50, 1e5)])
    expected = np.array([first.call(*s) for s in states])
    virtual = CompiledDynamics(paper_model, None).mach
    assert np.array_equal(np.array([virtual.call(*s) for s in states]).view(np.int64),
                          expected.view(np.int64))

    def not_again(*args, **kwargs):
        raise AssertionError("built again")

    monkeypatch.setattr(functions, "_BUILT", {})
    monkeypatch.setattr(functions, "_function", not_again)
    monkeypatch.setattr(ca.Function, "serialize", not_again)
    again = CompiledDynamics(paper_model, tmp_path).mach
    assert "External" in str(again.function)
    assert np.array_equal(np.array([again.call(*s) for s in states]).view(np.int64),
                          expected.view(np.int64))
