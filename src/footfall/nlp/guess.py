"""The default initial guess, and a guess from another plan.

The default: move the body forward at constant speed, put each stance foot
on its foothold (the problem's ``footholds``: under the hip at mid-stance, or
the MIQP's), swing it on an arc to the next foothold, and solve the body
height and the joint angles by inverse kinematics on the robot's model, so
that the stance legs reach their footholds.

A guess close to feasible is what makes the solve fast and reliable: it meets
every linear constraint and the kinematics nearly.
"""

from __future__ import annotations

import numpy as np

from footfall.gaits import stance_runs
from footfall.nlp.structure import axis_friction
from footfall.plan import lever_origin


def _runs(S: np.ndarray, periodic: bool = True) -> list[tuple[int, int]]:
    """Stance runs [start, end] (inclusive) over the distinct knots; for a
    periodic row (knot N-1 = knot 0) a run may wrap past the end."""
    s = S[:-1] if periodic else S
    M = len(s)
    if not s.any():
        return []
    if s.all():
        return [(0, M - 1)]
    runs = []
    start = int(np.argmax(~s)) if periodic else 0
    k = 0
    while k < M:
        i = (start + k) % M if periodic else k
        if s[i]:
            j = 0
            while k + j < M and s[(i + j) % M if periodic else i + j]:
                j += 1
            runs.append((start + k, start + k + j - 1) if periodic else (k, k + j - 1))
            k += j
        else:
            k += 1
    return runs


def foot_guess(S, hip_x, clearance, stride, height=0.0, lift=0.02, periodic=True):
    """Foot (x, z) at each knot for one schedule row; hip_x(n) is the hip's x
    at a (possibly fractional) knot index n. Stance feet sit under the hip at
    mid-stance; swing feet move linearly between footholds on an arc.

    For a periodic row, knot n + (N-1) is knot n shifted by `stride`.
    """
    N = len(S)
    M = N - 1 if periodic else N
    x, z = np.empty(N), np.empty(N)
    runs = _runs(S, periodic)
    if not runs:  # never touches down: keep it under the hip, lifted
        x[:] = [hip_x(float(n)) for n in range(N)]
        z[:] = height + clearance + lift
        return x, z
    shifts = (-M, 0, M) if periodic else (0,)

    def hx(k):  # hip x at an unwrapped knot index
        return hip_x(k % M) + (k // M) * stride if periodic else hip_x(k)

    holds = [(a, b, hx(0.5 * (a + b))) for a, b in runs]
    for k in range(M):
        placed = False
        for a, b, fx in holds:
            for sh in shifts:
                if a + sh <= k <= b + sh:
                    x[k], z[k] = fx + (sh // M) * stride if periodic else fx, height
                    placed = True
        if placed:
            continue
        before = [
            (b + sh, fx + (sh // M if periodic else 0) * stride)
            for a, b, fx in holds
            for sh in shifts
            if b + sh < k
        ]
        after = [
            (a + sh, fx + (sh // M if periodic else 0) * stride)
            for a, b, fx in holds
            for sh in shifts
            if a + sh > k
        ]
        prev = max(before) if before else None
        nxt = min(after) if after else None
        if prev is None:  # before the first touch-down (non-periodic)
            prev = (-1, hip_x(0.0))
        if nxt is None:
            nxt = (N, hip_x(float(N - 1)))
        phase = (k - prev[0]) / (nxt[0] - prev[0])
        x[k] = prev[1] + phase * (nxt[1] - prev[1])
        z[k] = height + clearance + lift * np.sin(np.pi * phase)
    if periodic:
        x[M], z[M] = x[0] + stride, z[0]
    return x, z


def hip_offsets(problem) -> list[np.ndarray]:
    """Each hip relative to the base origin in the plan's axes (planar: x, z),
    at the nominal pose with the base at the origin and level [m]."""
    q = _at_origin(problem)
    axes = list(problem.structure.axes)
    return [np.asarray(problem.model.hip_point(f)(q)).ravel()[axes] for f in problem.robot.feet]


def _at_origin(problem) -> np.ndarray:
    """The nominal pose with the base at the origin and level."""
    q = problem.robot.nominal_q()
    q[[problem.base_x_index, problem.base_z_index, *problem.orientation_index]] = 0.0
    return q


def _angular_momentum(problem, q, v) -> np.ndarray:
    """[N, a] angular momentum about the COM [kg m^2/s] at each knot, in the
    plan's axes (planar: world y)."""
    axes = list(problem.structure.rot_axes)
    return np.array(
        [np.asarray(problem.model.momentum(qn, vn)[1]).ravel()[axes] for qn, vn in zip(q, v)]
    )


def _ik(problem, base_x, feet, stance, iterations: int = 30) -> np.ndarray:
    """Positions q [N, nq] with the base at base_x, level, whose stance feet
    reach `feet` [feet, N, d] (the plan's axes) and whose swing feet come
    close, staying near the nominal pose: damped least squares on the body
    height and the joint angles, all knots at once."""
    import casadi as ca

    fn = _ik_function(problem)
    N, nq = problem.N, problem.nq
    d = feet.shape[-1]
    q = np.tile(_at_origin(problem), (N, 1))
    q[:, problem.base_x_index] = base_x
    q[:, problem.base_z_index] = problem.robot.nominal_q()[problem.base_z_index]
    free = [problem.base_z_index] + problem.model.joint_index.tolist()
    target = feet.transpose(1, 0, 2).reshape(N, -1)  # [N, d F]
    weight = np.repeat(np.where(stance.T, 1.0, 0.3), d, axis=1)  # swing feet: softly
    q_nom = problem.robot.nominal_q()[free]
    reg = 0.03
    lam = 1e-3
    for _ in range(iterations):
        p, J = fn(ca.DM(q.T))
        p = np.asarray(p).T  # [N, d F]
        J = np.asarray(J).T.reshape(N, -1, nq)[:, :, free]  # [N, d F, k]
        r = np.concatenate([weight * (p - target), reg * (q[:, free] - q_nom)], axis=1)
        A = np.concatenate(
            [
                weight[:, :, None] * J,
                np.broadcast_to(reg * np.eye(len(free)), (N, len(free), len(free))),
            ],
            axis=1,
        )
        H = np.einsum("nri,nrj->nij", A, A) + lam * np.eye(len(free))
        step = np.linalg.solve(H, -np.einsum("nri,nr->ni", A, r)[..., None])[..., 0]
        q[:, free] += step
        if np.max(np.abs(step)) < 1e-10:
            break
    return np.clip(q, *problem.robot.bend_limits())


_IK_FUNCTIONS: dict = {}


def _ik_function(problem):
    """q [nq x N] -> (feet in the plan's axes [d F x N], their Jacobians
    [d F nq x N]), mapped over knots."""
    import casadi as ca

    key = (problem.robot.name, str(problem.robot.urdf_path), problem.N)
    if key not in _IK_FUNCTIONS:
        m = problem.model
        q = ca.SX.sym("q", problem.nq)
        axes = list(problem.structure.axes)
        feet = ca.vertcat(*[m.point(f.frame, f.point)(q)[axes] for f in problem.robot.feet])
        J = ca.jacobian(feet, q)
        fn = ca.Function("ik", [q], [feet, ca.vec(J.T)])
        _IK_FUNCTIONS[key] = fn.map(problem.N)
    return _IK_FUNCTIONS[key]


def initial_guess(problem) -> np.ndarray:
    """A full decision vector for `problem`."""
    robot, gait = problem.robot, problem.gait
    N, T, stride = problem.N, problem.T, gait.stride
    nf = len(robot.feet)
    S = gait.schedule
    fh = problem.footholds
    h = np.full(N - 1, T / (N - 1))
    base_x = problem.start_x + np.linspace(0.0, stride, N)
    offsets = hip_offsets(problem)
    axes, up = list(problem.structure.axes), problem.up
    d = len(axes)
    model = problem.model
    # a spatial robot's feet keep their nominal side offset
    home = _at_origin(problem)
    side = [float(np.asarray(model.point(f.frame, f.point)(home)).ravel()[1]) for f in robot.feet]
    # foot x: footholds in stance, linear between them in swing (over the
    # whole stride: a mirrored gait's feet swing on as their mirror feet)
    feet = np.zeros((nf, N, d))
    whole, travel = gait.whole_stride()
    M = whole.shape[1] - 1
    for i in range(nf):
        fx, _ = foot_guess(
            whole[i],
            lambda n, i=i: problem.start_x + stride * n / (N - 1) + offsets[i][0],
            gait.clearance,
            travel,
            periodic=gait.periodic,
        )
        x = np.full(M + 1, np.nan)
        x[:N] = np.where(S[i], fh["x"][i], np.nan)
        if gait.mirrored:  # the second half: the mirror foot's footholds, a stride on
            j = gait.mirror_pairs()[i]
            x[N - 1 :] = np.where(S[j], fh["x"][j] + stride, np.nan)
        known = np.flatnonzero(np.isfinite(x))
        swing = np.flatnonzero(~np.isfinite(x))
        if known.size and swing.size:
            if gait.periodic:
                ks = np.concatenate([known - M, known, known + M])
                xs = np.concatenate([x[known] - travel, x[known], x[known] + travel])
            else:
                ks, xs = known, x[known]
            x[swing] = np.interp(swing, ks, xs, left=fx[swing[0]], right=fx[swing[-1]])
        elif not known.size:
            x = fx
        x = x[:N]
        # swing height: clear the terrain under the foot, on an arc
        ground, _ = problem.profile(x)
        feet[i, :, 0] = x
        feet[i, :, up] = np.where(S[i], fh["z"][i], ground + gait.clearance + 0.02)
        if d == 3:
            feet[i, :, 1] = side[i]
    q = _ik(problem, base_x, feet, S)
    com = np.array([np.asarray(model.com(qn)).ravel()[axes] for qn in q])
    shift = com[0, 0] - problem.start_x
    q[:, problem.base_x_index] -= shift
    com[:, 0] -= shift
    com[-1, 0] = problem.start_x + stride  # exact task value
    if d == 3:
        q[:, model.base.y_index] -= com[0, 1]
        com[:, 1] -= com[0, 1]
    if gait.mirrored:  # the last pose is the first one's mirror image, exactly
        q[-1] = problem.robot.mirror()[0] @ q[0]
        q[-1, problem.base_x_index] = q[0, problem.base_x_index] + stride
        com[-1] = com[0] * [1.0, -1.0, 1.0] + [stride, 0.0, 0.0]
    com[:, up] = np.maximum(com[:, up], problem.ground + problem.options.min_com_height)
    v = np.zeros((N, problem.nv))
    v[1:] = model.base.rates_between(q[:-1], q[1:], h[:, None])
    lim = robot.limits()  # a leg's IK may jump between knots faster than its motors turn
    v = np.clip(v, lim["v_lower"], lim["v_upper"])
    # knot 0 of a periodic gait is knot N-1 again (mirrored for a mirrored gait)
    Mv, Mc = np.eye(problem.nv), np.eye(d)
    if gait.mirrored:
        Mv = problem.robot.mirror()[1]
        Mc = np.diag([1.0, -1.0, 1.0])
    v[0] = Mv.T @ v[-1] if gait.periodic else 0.0
    comdot = np.zeros((N, d))
    comdot[1:] = np.diff(com, axis=0) / h[:, None]
    comdot[0] = Mc.T @ comdot[-1] if gait.periodic else 0.0
    comdot[:, 0] = np.maximum(comdot[:, 0], 0.0)
    comdot[0, up] = 0.0
    if gait.periodic:
        comdot[-1] = Mc @ comdot[0]
    else:
        v[-1] = 0.0
        comdot[-1] = 0.0
    H = _angular_momentum(problem, q, v)
    # stance feet at their footholds (linear constraints hold); swing feet
    # where the legs put them (kinematics hold), lifted to the clearance
    r = np.zeros((nf, N, d))
    for i, f in enumerate(robot.feet):
        point = model.point(f.frame, f.point)
        r[i] = np.array([np.asarray(point(qn)).ravel()[axes] for qn in q])
        r[i, S[i], 0] = fh["x"][i, S[i]]
        r[i, S[i], up] = fh["z"][i, S[i]]
        if d == 3:  # where the IK aimed, so no stance foot slides sideways
            r[i, S[i], 1] = side[i]
        r[i, ~S[i], up] = np.maximum(r[i, ~S[i], up], problem.ground + gait.clearance)
    # forces: what the guessed COM motion needs, shared by the loaded feet and
    # kept inside the friction cone (in units of m g)
    g = problem.g
    need = np.diff(comdot, axis=0) / h[:, None] / g
    need[:, up] += 1.0
    loaded = problem.loaded
    down = loaded.sum(axis=0)
    f = np.zeros((nf, N - 1, d))
    fz = np.clip(need[:, up], 0.0, problem.options.max_force)
    mu = axis_friction(gait.friction, d)
    for i in range(nf):
        share = np.where(loaded[i], 1.0 / np.maximum(down, 1), 0.0)
        f[i, :, up] = share * fz
        for k in range(d):
            if k != up:
                f[i, :, k] = np.clip(share * need[:, k], -mu * f[i, :, up], mu * f[i, :, up])
    return _assemble(problem, h, q, v, com, comdot, H, r, f)


def guess_from_plan(problem, plan) -> np.ndarray:
    """A full decision vector for `problem` from another plan's trajectory
    (an MIQP plan, or a solved NLP plan on a coarser grid): q, v, the COM,
    its velocity, the angular momentum, the feet and the forces of `plan`,
    interpolated linearly onto the problem's time grid: the plan's own time
    steps when it has the problem's knot count (a solved plan then gives its
    own solution back), else uniform steps T/(N-1), with the plan's time
    stretched onto the problem's duration T.

    Each stance phase's foot stands where `plan` has it then (the mean over
    the phase), moved inside the phase's terrain segment, so the linear
    constraints hold; the rest is what `plan` says, so the guess keeps its
    COM path and body motion instead of the straight line of
    :func:`initial_guess`. The plan must have the problem's robot and cover
    its duration (times beyond the plan's end hold its last value).
    """
    N, T, nf = problem.N, problem.T, len(problem.robot.feet)
    span = float(plan.t[-1] - plan.t[0])
    if plan.knots == N:  # the same grid: keep the plan's own time steps, as
        # they are (also outside the problem's bounds; the solver moves them in)
        h = np.diff(plan.t)
        t = np.asarray(plan.t, dtype=float)
    else:  # uniform steps; the plan's time is stretched onto the problem's
        h = np.full(N - 1, T / (N - 1))
        t = np.linspace(0.0, 1.0, N) * span + plan.t[0]

    def lerp(a):
        a = np.asarray(a, dtype=float)
        if a.ndim == 1:
            return np.interp(t, plan.t, a)
        return np.stack([np.interp(t, plan.t, a[:, j]) for j in range(a.shape[1])], axis=1)

    axes, up = list(problem.structure.axes), problem.up
    d = len(axes)
    q = lerp(plan.q)
    com = lerp(plan.com)[:, axes]
    comdot = lerp(plan.com_velocity)[:, axes]
    same = plan.knots == N
    v = lerp(plan.v) if same else np.zeros((N, problem.nv))
    if not same:  # finite differences, a start that either integration corrects
        v[1:] = problem.model.base.rates_between(q[:-1], q[1:], h[:, None])
        comdot[1:] = np.diff(com, axis=0) / h[:, None]
    if not problem.gait.periodic:
        v[0] = v[-1] = 0.0
        comdot[0] = comdot[-1] = 0.0
    com[0, 0] = problem.start_x
    com[-1, 0] = problem.start_x + problem.gait.stride
    H = _angular_momentum(problem, q, v)

    S, fh = problem.stance, problem.footholds
    names = [f.name for f in problem.robot.feet]
    r = np.zeros((nf, N, d))
    f = np.zeros((nf, N - 1, d))
    mg = problem.mass * problem.g
    tm = 0.5 * (t[:-1] + t[1:])  # interval midpoints
    loaded = problem.loaded
    for i, name in enumerate(names):
        foot = plan.foot(name)
        pos = lerp(foot.position)
        r[i] = pos[:, axes]
        # each stance phase stands where the plan has the foot then (its mean
        # over the phase; a rolling foot's contact point moves as the plan's
        # does), inside the phase's segment, at the segment's height
        rolling = problem.robot.feet[i].rolling
        for run in stance_runs(S[i]):
            x = float(np.mean(pos[run, 0]))
            lo, hi = fh["x_min"][i, run[0]], fh["x_max"][i, run[0]]
            inside = x if problem.flat else min(max(x, lo), hi)
            r[i, run, 0] = pos[run, 0] + (inside - x) if rolling else inside
        r[i, S[i], up] = fh["z"][i, S[i]]
        ground, _ = problem.profile(r[i, :, 0])
        r[i, ~S[i], up] = np.maximum(r[i, ~S[i], up], ground[~S[i]] + problem.gait.clearance)
        # the force is constant over each interval of the plan: take the one
        # holding each interval's midpoint
        k = np.clip(np.searchsorted(plan.t, tm) - 1, 0, plan.knots - 2)
        f[i] = foot.force[k][:, axes] / mg
        f[i, ~loaded[i]] = 0.0
        f[i, :, up] = np.clip(f[i, :, up], 0.0, problem.options.max_force)
        mu = axis_friction(problem.gait.friction, d)
        for j in range(d):
            if j != up:
                f[i, :, j] = np.clip(f[i, :, j], -mu * f[i, :, up], mu * f[i, :, up])
    return _assemble(problem, h, q, v, com, comdot, H, r, f)


def _assemble(problem, h, q, v, com, comdot, H, r, f) -> np.ndarray:
    """The decision vector, with Hdot the torque of the forces f [m g] at
    the feet r about the COM over each interval (eq. 12), the COM taken as
    the NLP's integration does (see footfall.nlp.structure)."""
    mg = problem.mass * problem.g
    Hdot = np.zeros((len(h), len(problem.structure.rot_axes)))
    lever = lever_origin(problem.options.integration, com[:-1], comdot[:-1], comdot[1:], h[:, None])
    for i in range(r.shape[0]):
        arm = r[i, :-1] - lever
        if Hdot.shape[1] == 1:  # planar (x, z): the torque about world y
            Hdot[:, 0] += mg * (arm[:, 1] * f[i, :, 0] - arm[:, 0] * f[i, :, 1])
        else:
            Hdot += mg * np.cross(arm, f[i])
    return problem.variable_vector(
        dict(h=h, q=q, v=v, com=com, comdot=comdot, H=H, Hdot=Hdot, r=r, f=f)
    )
