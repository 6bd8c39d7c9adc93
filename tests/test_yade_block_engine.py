"""BlockEngine and the block helpers inside the real Debian YADE (yade -n -x):
engine identity and attributes, helpers, the cross-check against the core's
standalone loop, bodies added and erased mid-run, O.save/O.load, misuse,
blow-ups, other YADE engines on the same bodies, threads. Each test runs a
YADE script through helpers_yade.run_yade and prints what it measured."""
import math

import pytest

from helpers_yade import needs_yade, run_yade

pytestmark = needs_yade


def test_engine_is_a_yade_engine_with_documented_attributes(tmp_path):
    r = run_yade("""
        import builtins
        O.materials.append(BlockMat(label='rock'))
        e = BlockEngine(label='blocks', verletMargin=0.01)
        O.engines = [ForceResetter(), e, NewtonIntegrator(gravity=(0, 0, -9.81))]
        report(identity=O.engines[1] is e, typename=type(O.engines[1]).__name__,
               label_global=builtins.blocks is e, iterPeriod=e.iterPeriod, margin=e.verletMargin,
               solver=e.solver, isEngine=isinstance(e, Engine), doc=BlockEngine.__doc__,
               matdoc=BlockMat.__doc__, margindoc=BlockEngine.verletMargin.__doc__)
        for bad, kw in (('kw', dict(verletMarginn=1)), ('solver', dict(solver='simplex'))):
            try:
                BlockEngine(**kw)
            except (TypeError, ValueError) as x:
                report(**{'refused_' + bad: str(x)})
        try:
            BlockMat(normalStiffness=-1.0)
        except ValueError as x:
            report(refused_material=str(x))
        O.bodies.append([planeWall((0, 0, 0), (0, 0, 1), 4.0, material='rock'),
                         boxBlock((0, 0, 0.5), (1, 1, 1), material='rock')])
        O.dt = 0.5 * blocks.criticalDt()
        O.run(20, True)
        z_live = O.bodies[1].state.pos[2]
        e.dead = True
        O.run(200, True)
        report(z_live=z_live, z_dead=O.bodies[1].state.pos[2], contacts=e.contactCount,
               force_dead=O.forces.f(1)[2], ids=e.blockIds, iter=O.iter)
    """, tmp_path)
    print({k: v for k, v in r.items() if "doc" not in k})
    assert r["identity"] and r["typename"] == "BlockEngine" and r["label_global"] and r["isEngine"]
    assert r["iterPeriod"] == 1 and r["margin"] == 0.01 and r["solver"] == "dedicated"
    for name, unit in (("verletMargin(=-1.0)", "[m]"), ("solver(='dedicated')", ""), ("mask(=0)", "")):
        assert name in r["doc"] and unit in r["doc"]
    assert "normalStiffness(=10000000000.0)" in r["matdoc"] and "[Pa/m]" in r["matdoc"]
    assert "[m]" in r["margindoc"] and "default -1.0" in r["margindoc"]
    assert "verletMarginn" in r["refused_kw"] and "simplex" in r["refused_solver"]
    assert "normalStiffness" in r["refused_material"] and "> 0" in r["refused_material"]
    assert r["ids"] == [0, 1] and r["iter"] == 220
    # alive: the cube rests on the floor; dead: no contact force, it falls in
    assert abs(r["z_live"] - 0.5) < 1e-5 and r["z_dead"] < r["z_live"] - 1e-3 and r["force_dead"] == 0


def test_block_helpers_match_the_core_blocks(tmp_path):
    r = run_yade("""
        import numpy as np
        from rockscour import _core
        rng = np.random.RandomState(3)
        corners = rng.normal(size=(12, 3))
        corners /= np.linalg.norm(corners, axis=1)[:, None]  # on a sphere: every point is a corner
        ref = _core.ConvexBlock.from_vertices(corners)
        b = block(vertices=corners)
        cb = _core.ConvexBlock.from_vertices(np.array([v.__getinitargs__() for v in b.shape.v]))
        d = ref.principal_moments
        report(shape=type(b.shape).__name__, mat=b.mat.label, aspherical=b.aspherical,
               mass_err=abs(b.state.mass - 2600 * ref.volume) / (2600 * ref.volume),
               pos_err=float(np.linalg.norm(np.array(b.state.pos.__getinitargs__()) - ref.centroid)),
               inertia_err=float(np.max(np.abs(np.sort(b.state.inertia.__getinitargs__()) - 2600 * np.sort(d)))
                                 / (2600 * max(d))),
               volume_err=abs(cb.volume - ref.volume) / ref.volume, bound=b.bound is None)
        p = block(planes=(np.vstack([np.eye(3), -np.eye(3)]), [1, 2, 3, 1, 2, 3]))
        report(planes_mass=p.state.mass)
        floor = planeWall((1, 2, 3), (0, 1, 1), 2.0)
        verts = np.array([v.__getinitargs__() for v in floor.shape.v]) + np.array(floor.state.pos.__getinitargs__())
        report(wall_dynamic=floor.dynamic, walls=len(boxWalls((0, 0, 0), (1, 1, 1), 0.1)),
               walls_lid=len(boxWalls((0, 0, 0), (1, 1, 1), 0.1, lid=True)))
        for name, call in (('open', lambda: block(planes=(np.eye(3), [1, 1, 1]))),
                           ('both', lambda: block(vertices=corners, planes=(np.eye(3), [1, 1, 1]))),
                           ('material', lambda: block(vertices=corners, material=FrictMat()))):
            try:
                call()
            except (ValueError, TypeError) as x:
                report(**{'refused_' + name: str(x)})
    """, tmp_path)
    print(r)
    assert r["shape"] == "Polyhedra" and r["mat"] == "rockscour-default" and r["aspherical"] and r["bound"]
    assert r["mass_err"] < 1e-12 and r["pos_err"] < 1e-12 and r["inertia_err"] < 1e-12 and r["volume_err"] < 1e-12
    assert abs(r["planes_mass"] - 2600 * 2 * 4 * 6) < 1e-9
    assert r["wall_dynamic"] is False and r["walls"] == 5 and r["walls_lid"] == 6
    assert "closed block needs at least 4 face planes" in r["refused_open"]
    assert "either" in r["refused_both"] and "BlockMat" in r["refused_material"]


CROSS_CHECK = """
        import numpy as np
        from rockscour.validation import yade_cases as yc
"""


def test_sliding_block_yade_vs_standalone(tmp_path):
    """Cube on a 30 deg plane, friction 20 deg, undamped, dt = half the
    critical one, 1 s: YADE (BlockEngine + NewtonIntegrator) against the core's
    standalone loop, both from rest (YADE given the leapfrog start v(-dt/2))."""
    r = run_yade(CROSS_CHECK + """
        from rockscour.validation.dem_cases import sliding_distance
        scene, g = yc.sliding_block_scene()
        mat = yc.material_args(1e10, 20.0)
        dt = 0.5 * yc.critical_dt(scene, mat)
        steps = 100 * int(round(0.01 / dt))
        ps, qs = yc.run_standalone(scene, mat, g, 0.0, dt, steps, 100)
        py, qy = yc.run_yade(scene, mat, g, 0.0, dt, steps, 100)
        exact = sliding_distance(steps * dt, math.radians(30), math.radians(20))
        report(diff=float(np.linalg.norm(ps - py, axis=-1).max()), angle=float(yc.rotation_angles(qs, qy).max()),
               travel=float(ps[-1, 0, 0] - ps[0, 0, 0]), travel_yade=float(py[-1, 0, 0] - py[0, 0, 0]),
               exact=exact, steps=steps)
    """, tmp_path)
    model_error = abs(r["travel"] - r["exact"])
    print(f"sliding 1 s, {r['steps']} steps: travelled {r['travel']:.6f} m (core) {r['travel_yade']:.6f} m (YADE), "
          f"analytic {r['exact']:.6f}; YADE vs core max {r['diff']:.2e} m, {r['angle']:.2e} rad; core vs analytic "
          f"{model_error:.2e} m")
    # both drivers give one trajectory, to round-off
    assert r["diff"] < 1e-9 and r["angle"] < 1e-6
    assert abs(r["travel_yade"] - r["exact"]) < model_error + 2e-5 * r["travel"]


@pytest.mark.parametrize("damping", [0.0, 0.2])
def test_pile_of_50_blocks_yade_vs_standalone(tmp_path, damping):
    """50 random boxes falling into an open box, 0.5 s, dt = 0.2 x critical.
    Free fall agrees to round-off; after the first impacts a pile amplifies
    any difference, so the yardstick is the core's own time-step error
    (dt against dt/2): YADE and the core differ by no more than that
    (x 4 with damping, plus the start offset explained below). That holds
    while the differences grow; once they reach a sizeable part of a block
    (the core's own dt/dt/2 gap past 1 % of the 0.1 m boxes, about 0.2 s in)
    the pile is chaotic, both gaps saturate at centimetres and their order
    is decided by round-off, which differs between CPUs: from there on the
    piles are compared as a whole (mean height within 1 %)."""
    r = run_yade(CROSS_CHECK + f"""
        scene, g = yc.pile_scene(50)
        mat = yc.material_args(1e9, 30.0)
        dt = 0.2 * yc.critical_dt(scene, mat)
        steps = int(round(0.5 / dt)); every = steps // 20
        ps, qs = yc.run_standalone(scene, mat, g, {damping}, dt, steps, every)
        ph, qh = yc.run_standalone(scene, mat, g, {damping}, dt / 2, 2 * steps, 2 * every)
        py, qy = yc.run_yade(scene, mat, g, {damping}, dt, steps, every)
        report(yade=np.linalg.norm(ps - py, axis=-1).max(axis=1).tolist(),
               half=np.linalg.norm(ps - ph, axis=-1).max(axis=1).tolist(),
               fall=float(ps[0, :, 2].mean() - ps[-1, :, 2].mean()), contacts=blocks.contactCount,
               dt=dt, t=[k * every * dt for k in range(len(ps))],
               height=[float(ps[-1, :, 2].mean()), float(py[-1, :, 2].mean())])
    """, tmp_path)
    factor = 1.0 if damping == 0 else 4.0
    print(f"damping {damping}: fell {r['fall']:.3f} m, {r['contacts']} contacts at the end; max |YADE - core| per "
          f"sample: {['%.1e' % v for v in r['yade']]}; core dt vs dt/2: {['%.1e' % v for v in r['half']]}")
    assert r["fall"] > 0.05 and r["contacts"] > 20
    # Cundall damping switches on when a block starts to move: at rest that
    # sign is decided by round-off, which can shift a block's speed by
    # damping x g dt for good
    start = [damping * 9.81 * r["dt"] * t for t in r["t"]]
    free_fall = [k for k, v in enumerate(r["half"]) if v <= 1e-12]
    assert max(r["yade"][k] for k in free_fall) < 1e-12
    growing = [k for k, half in enumerate(r["half"]) if half < 1e-3]  # [m]: 1 % of a block
    assert len(growing) >= 8  # the first impacts are in (0.2 s of the 0.5 s)
    for k in growing:
        assert r["yade"][k] <= factor * r["half"][k] + start[k] + 1e-12
    assert abs(r["height"][0] - r["height"][1]) < 0.01 * r["height"][0]


def test_bodies_added_and_erased_mid_run(tmp_path):
    """A cube sliding with friction (its shear history matters) beside other
    blocks: erasing one of them (a lower body id, so the cube's block and
    contact are renumbered in the core) and adding a new one mid-run leaves
    the sliding cube's trajectory bitwise as in a run without them; the new
    block lands."""
    r = run_yade("""
        import numpy as np
        def scene(extra):
            O.reset()
            O.materials.append(BlockMat(label='rock', frictionAngle=math.radians(20), density=2600))
            O.bodies.append(planeWall((0, 0, 0), (0, 0, 1), 40.0, material='rock'))
            # erased below: it comes before the slider, so the slider's block and pair are renumbered
            other = O.bodies.append(boxBlock((0, 10, 0.5), (1, 1, 1), material='rock')) if extra else None
            slider = O.bodies.append(boxBlock((0, 0, 0.5 - 2600 * 9.81 * math.cos(math.radians(30)) / 1e10),
                                              (1, 1, 1), material='rock'))
            O.engines = [ForceResetter(), BlockEngine(label='blocks'),
                         NewtonIntegrator(damping=0, gravity=(9.81 * math.sin(math.radians(30)), 0,
                                                              -9.81 * math.cos(math.radians(30))))]
            O.dt = 1e-4
            return slider, other
        track = {}
        for extra in (False, True):
            slider, other = scene(extra)
            xs = []
            for k in range(6):
                O.run(500, True)
                xs.append(O.bodies[slider].state.pos.__getinitargs__())
                if extra and k == 1:
                    O.bodies.erase(other)
                    added = O.bodies.append(boxBlock((0, -10, 0.7), (1, 1, 1), material='rock'))
            track[extra] = xs
        report(same=track[False] == track[True], travelled=track[True][-1][0], ids_after=blocks.blockIds,
               added_z=O.bodies[added].state.pos[2], added_id=added, added_contact=O.forces.f(added)[2])
    """, tmp_path)
    print(r)
    assert r["same"], "erasing/adding other bodies changed the sliding cube's trajectory"
    assert r["travelled"] > 0.01
    assert r["ids_after"] == [0, 2, r["added_id"]]
    # the added cube fell 0.2 m and touches the ground (it bounces: undamped)
    assert r["added_z"] < 0.7 - 0.05 and r["added_z"] > 0.4


def test_plain_save_and_load_are_refused_with_a_clear_message(tmp_path):
    r = run_yade("""
        for how in ('file', 'tmp'):
            O.reset()
            O.bodies.append([planeWall((0, 0, 0), (0, 0, 1), 4.0), boxBlock((0, 0, 0.5), (1, 1, 1))])
            O.engines = [ForceResetter(), BlockEngine(label='blocks'), NewtonIntegrator()]
            O.dt = 0.5 * blocks.criticalDt()
            O.run(10, True)
            if how == 'file':
                O.save('scene.yade.gz'); O.load('scene.yade.gz')
            else:
                O.saveTmp(); O.loadTmp()
            try:
                O.step()
                report(**{how: 'resumed'})
            except Exception as x:
                report(**{how: str(x)})
    """, tmp_path)
    print(r)
    for how in ("file", "tmp"):
        assert "O.load" in r[how] and "rockscour.save(path)" in r[how] and "rockscour.load(path)" in r[how]


def test_misuse_gets_a_clear_error(tmp_path):
    r = run_yade("""
        from yade import utils
        def attempt(name, engines, bodies=(), dt=None):
            O.reset()
            O.materials.append(BlockMat(label='rock'))
            O.bodies.append([planeWall((0, 0, 0), (0, 0, 1), 4.0, material='rock'),
                             boxBlock((0, 0, 0.5), (1, 1, 1), material='rock')] + [b() for b in bodies])
            O.engines = engines()
            O.dt = dt or 1e-5
            try:
                O.step()
                report(**{name: 'accepted'})
            except Exception as x:
                report(**{name: str(x)})
        attempt('after_newton', lambda: [ForceResetter(), NewtonIntegrator(), BlockEngine()])
        attempt('no_resetter', lambda: [BlockEngine(), NewtonIntegrator()])
        attempt('resetter_between', lambda: [ForceResetter(), BlockEngine(), ForceResetter(), NewtonIntegrator()])
        attempt('iter_period', lambda: [ForceResetter(), BlockEngine(iterPeriod=2), NewtonIntegrator()])
        attempt('dt', lambda: [ForceResetter(), BlockEngine(label='blocks'), NewtonIntegrator()], dt=1.0)
        report(critical=blocks.criticalDt())
        attempt('sphere_blockmat', lambda: [ForceResetter(), BlockEngine(), NewtonIntegrator()],
                bodies=[lambda: utils.sphere((5, 5, 5), 0.5, material=O.materials['rock'])])
        attempt('polyhedron_frictmat', lambda: [ForceResetter(), BlockEngine(), NewtonIntegrator()],
                bodies=[lambda: utils.polyhedron([(4, 4, 4), (5, 4, 4), (4, 5, 4), (4, 4, 5)], material=FrictMat())])
        attempt('double_polyhedra_law', lambda: [ForceResetter(), BlockEngine(), InteractionLoop(
            [Ig2_Polyhedra_Polyhedra_PolyhedraGeom()], [Ip2_PolyhedraMat_PolyhedraMat_PolyhedraPhys()],
            [Law2_PolyhedraGeom_PolyhedraPhys_Volumetric()]), NewtonIntegrator()])
        attempt('plain_spheres_ignored', lambda: [ForceResetter(), BlockEngine(), NewtonIntegrator()],
                bodies=[lambda: utils.sphere((5, 5, 5), 0.5, material=FrictMat())])
        attempt('two_engines', lambda: [ForceResetter(), BlockEngine(label='a'), BlockEngine(label='b'),
                                        NewtonIntegrator()])
        attempt('two_engines_apart', lambda: [ForceResetter(), BlockEngine(label='a', mask=1),
                                              BlockEngine(label='b', mask=2), NewtonIntegrator()])
    """, tmp_path)
    for k, v in r.items():
        print(f"{k}: {str(v)[:300]}")
    assert "after NewtonIntegrator" in r["after_newton"] and "Put it before" in r["after_newton"]
    assert "ForceResetter must come before" in r["no_resetter"]
    assert "ForceResetter between it and NewtonIntegrator" in r["resetter_between"]
    assert "iterPeriod = 2" in r["iter_period"]
    assert "O.dt = 1 s exceeds the critical time step" in r["dt"] and "blocks.criticalDt()" in r["dt"]
    assert f"{r['critical']:.6g}" in r["dt"]
    assert "body 2 has a BlockMat but a Sphere shape" in r["sphere_blockmat"]
    assert "body 2 has a Polyhedra shape but a FrictMat material" in r["polyhedron_frictmat"]
    assert "Ig2_Polyhedra_Polyhedra_PolyhedraGeom" in r["double_polyhedra_law"]
    assert r["plain_spheres_ignored"] == "accepted"
    # two engines on the same bodies doubled every contact force
    assert "BlockEngine 'b' in O.engines acts on the same bodies" in r["two_engines"] and "twice" in r["two_engines"]
    assert r["two_engines_apart"] == "accepted"


def test_blow_up_stops_at_its_step_naming_the_body(tmp_path):
    r = run_yade("""
        O.bodies.append([planeWall((0, 0, 0), (0, 0, 1), 4.0), boxBlock((0, 0, 0.5), (1, 1, 1)),
                         boxBlock((3, 0, 0.5), (1, 1, 1))])
        O.engines = [ForceResetter(), BlockEngine(label='blocks'), NewtonIntegrator()]
        O.dt = 0.5 * blocks.criticalDt()
        O.run(50, True)
        O.bodies[2].state.vel = Vector3(float('nan'), 0, 0)
        try:
            O.run(100, True)
        except Exception as x:
            report(nan=str(x), nan_iter=O.iter)
        O.bodies[2].state.vel = Vector3(0, 0, -1e4)  # tunnels through the floor in a step
        try:
            O.run(100, True)
        except Exception as x:
            report(fast=str(x), fast_iter=O.iter)
    """, tmp_path)
    print(r)
    # the NaN velocity set after 50 steps is caught at step 50; the 1e4 m/s
    # (set after the failed step, which YADE then completes without the
    # engine) at the next one
    assert "body 2 has a non-finite state at step 50" in r["nan"] and r["nan_iter"] == 50
    assert "at O.iter = 50" in r["nan"]
    assert "body 2 moves" in r["fast"] and "at step 51" in r["fast"] and r["fast_iter"] == 51


def test_other_yade_engines_act_on_the_same_bodies(tmp_path):
    """A ForceEngine pushing a block on a flat floor (friction 20 deg, pushed
    by 2 x mu m g: it accelerates at mu g), a kinematic floor dragging a block
    until it moves with it, and yade.plot recording through a PyRunner."""
    r = run_yade("""
        from yade import plot
        mu = math.tan(math.radians(20))
        O.materials.append(BlockMat(label='rock', frictionAngle=math.radians(20), normalDamping=0.3))
        rest = 2600 * 9.81 / 1e10
        floor = O.bodies.append(planeWall((0, 0, 0), (0, 0, 1), 400.0, material='rock'))
        belt = O.bodies.append(planeWall((0, 50, 1), (0, 0, 1), 20.0, thickness=1.0, material='rock'))
        pushed = O.bodies.append(boxBlock((0, 0, 0.5 - rest), (1, 1, 1), material='rock'))
        dragged = O.bodies.append(boxBlock((0, 50, 1.5 - rest), (1, 1, 1), material='rock'))
        m = O.bodies[pushed].state.mass
        O.bodies[belt].state.vel = Vector3(0.5, 0, 0)
        O.engines = [ForceResetter(), ForceEngine(ids=[pushed], force=(2 * mu * m * 9.81, 0, 0)),
                     BlockEngine(label='blocks'), NewtonIntegrator(damping=0, gravity=(0, 0, -9.81)),
                     PyRunner(iterPeriod=100, command="plot.addData(t=O.time, x=O.bodies[%d].state.pos[0])" % pushed)]
        O.dt = 0.5 * blocks.criticalDt()
        O.run(int(round(1.0 / O.dt)), True)
        report(x=O.bodies[pushed].state.pos[0], t=O.time, exact=0.5 * mu * 9.81 * O.time ** 2,
               belt_x=O.bodies[belt].state.pos[0], dragged_v=O.bodies[dragged].state.vel[0],
               recorded=len(plot.data['x']))
    """, tmp_path)
    print(r)
    assert abs(r["x"] - r["exact"]) < 2e-3 * r["exact"]
    assert abs(r["belt_x"] - 0.5 * r["t"]) < 1e-6
    # mu g = 3.6 m/s^2 brings it to the belt speed 0.5 m/s within 0.14 s, then it rides along
    assert abs(r["dragged_v"] - 0.5) < 5e-3
    assert r["recorded"] >= 10


def test_two_threads_give_the_same_pile(tmp_path):
    script = CROSS_CHECK + """
        scene, g = yc.pile_scene(50)
        mat = yc.material_args(1e9, 30.0)
        dt = 0.2 * yc.critical_dt(scene, mat)
        py, qy = yc.run_yade(scene, mat, g, 0.2, dt, 3000, 1000)
        # Kokkos threads as seen from the thread O.run steps the engines in
        O.engines = O.engines + [PyRunner(iterPeriod=1, command="report(threads=kokkos_info()['concurrency'])")]
        O.run(1, True)
        report(p=py.tolist(), q=qy.tolist())
    """
    one = run_yade(script, tmp_path, threads=1)
    two = run_yade(script, tmp_path, threads=2)
    print(f"threads {one['threads']} and {two['threads']}: identical = {one['p'] == two['p']}")
    assert one["threads"] == 1 and two["threads"] == 2
    assert one["p"] == two["p"] and one["q"] == two["q"]


def test_importable_in_yade_batch_and_the_interactive_shell(tmp_path):
    """yade-batch runs a parameter table of block scripts; the interactive
    shell (commands on stdin) imports the engines too."""
    import subprocess
    (tmp_path / "table.txt").write_text("description friction\nlow 20\nhigh 40\n")
    (tmp_path / "job.py").write_text(
        "from yade import utils\nutils.readParamsFromTable(friction=30)\nfrom yade.params.table import friction\n"
        "import math\nfrom rockscour import *\n"
        "O.materials.append(BlockMat(label='rock', frictionAngle=math.radians(friction)))\n"
        "O.bodies.append([planeWall((0, 0, 0), (0, 0, 1), 4.0, material='rock'),"
        " boxBlock((0, 0, 0.5), (1, 1, 1), material='rock')])\n"
        "O.engines = [ForceResetter(), BlockEngine(label='blocks'), NewtonIntegrator(gravity=(0, 0, -9.81))]\n"
        "O.dt = 0.5 * blocks.criticalDt()\nO.run(100, True)\nprint('BATCH', friction, blocks.contactCount)\n")
    subprocess.run(["yade-batch", "-j1", "--disable-pynotify", "table.txt", "job.py"], cwd=tmp_path,
                   capture_output=True, text=True, timeout=300)
    logs = {name: (tmp_path / f"job.py.{name}.log").read_text() for name in ("low", "high")}
    print({k: [l for l in v.splitlines() if l.startswith("BATCH")] for k, v in logs.items()})
    assert "BATCH 20 1" in logs["low"] and "BATCH 40 1" in logs["high"]
    shell = subprocess.run(["yade", "-n"], input="from rockscour import *\nprint('SHELL', BlockEngine.__name__, "
                           "FluidEngine.__name__)\nexit()\n", capture_output=True, text=True, timeout=120,
                           cwd=tmp_path)
    assert "SHELL BlockEngine FluidEngine" in shell.stdout, shell.stdout[-2000:] + shell.stderr[-2000:]


def test_mask_dynamic_toggle_and_bonds_through_the_engine(tmp_path):
    """mask selects the bodies the engine handles; a wall released mid-run
    (b.dynamic = True) starts to fall onto the floor and rests there; a
    cohesive joint bonded through the engine holds a cube under a ceiling."""
    r = run_yade("""
        O.materials.append(BlockMat(label='rock'))
        # cohesion too: with c = 0 a joint in tension has no shear strength (Mohr-Coulomb), so
        # round-off shear would break it
        O.materials.append(BlockMat(label='glue', tensileStrength=1e6, cohesion=1e6, normalDamping=0.5))
        floor = O.bodies.append(planeWall((0, 0, 0), (0, 0, 1), 20.0, material='rock', mask=1))
        held = O.bodies.append(boxBlock((0, 0, 2.0), (1, 1, 1), material='rock', fixed=True, mask=1))
        ignored = O.bodies.append(boxBlock((5, 0, 0.5), (1, 1, 1), material='rock', mask=2))
        ceiling = O.bodies.append(planeWall((8, 0, 3.0), (0, 0, -1), 4.0, material='glue', mask=1))
        hanging = O.bodies.append(boxBlock((8, 0, 2.5 + 1e-6), (1, 1, 1), material='glue', mask=1))
        O.engines = [ForceResetter(), BlockEngine(label='blocks', mask=1), NewtonIntegrator(gravity=(0, 0, -9.81))]
        O.dt = 0.5 * blocks.criticalDt()
        O.run(1, True)
        bonded = blocks.bondContacts()
        O.run(2000, True)
        report(ids=blocks.blockIds, held_z=O.bodies[held].state.pos[2], bonded=bonded,
               ignored_z=O.bodies[ignored].state.pos[2], hanging_z=O.bodies[hanging].state.pos[2])
        O.bodies[held].dynamic = True   # released: falls 1 m onto the floor (and bounces)
        O.run(int(1.5 / O.dt), True)
        report(released_z=O.bodies[held].state.pos[2], released_vz=O.bodies[held].state.vel[2])
    """, tmp_path)
    print(r)
    assert r["ids"] == [0, 1, 3, 4]                   # body 2 has mask 2: not the engine's
    assert r["ignored_z"] < 0.5 - 0.05                # ... so nothing holds it up: it falls
    assert abs(r["held_z"] - 2.0) < 1e-12 and r["bonded"] == 1  # fixed until released; the glued joint bonded
    assert abs(r["hanging_z"] - 2.5) < 1e-4           # the bond holds the cube under the ceiling
    assert 0.45 < r["released_z"] < 1.0               # the released block came down onto the floor, not through
