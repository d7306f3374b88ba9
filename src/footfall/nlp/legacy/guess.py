"""The default initial guess: move the body forward at constant speed, put
each stance foot on its foothold (the problem's ``footholds``: under the hip
at mid-stance, or the MIQP's), swing it on an arc to the next foothold, set
the body height so that the stance legs reach, and solve the leg angles by
inverse kinematics.

A guess close to feasible is what makes the solve fast and reliable: it meets
every linear constraint and the kinematics nearly.
"""

from __future__ import annotations

import numpy as np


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
            prev = (0, hip_x(0.0)) if nxt is None else (nxt[0] - (nxt[0] + 1), hip_x(0.0))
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
    """(x, z) of each hip relative to the base origin at zero pitch [m]."""
    kin, robot = problem.kin, problem.robot
    out = []
    for f in robot.feet:
        p, _ = kin.eval_point(kin.point_model(f.frame, (0.0, 0.0, 0.0)), np.zeros(kin.nq))
        out.append(p[0])
    return out


def initial_guess(problem) -> np.ndarray:
    """A full decision vector for `problem`."""
    kin, robot, gait = problem.kin, problem.robot, problem.gait
    N, nq, T, stride = problem.N, problem.nq, problem.T, gait.stride
    nf = len(robot.feet)
    S = gait.schedule
    fh = problem.footholds
    h = np.full(N - 1, T / (N - 1))
    base_x = problem.start_x + np.linspace(0.0, stride, N)
    hips = [robot.index(f"{f.hip_joint}_q") for f in robot.feet]
    offsets = hip_offsets(problem)
    # foot x: footholds in stance, linear between them in swing
    feet = []
    for i in range(nf):
        fx, _ = foot_guess(
            S[i],
            lambda n, i=i: problem.start_x + stride * n / (N - 1) + offsets[i][0],
            gait.clearance,
            stride,
            periodic=gait.periodic,
        )
        x = np.where(S[i], fh["x"][i], np.nan)
        known = np.flatnonzero(S[i])
        swing = np.flatnonzero(~S[i])
        if known.size and swing.size:
            if gait.periodic:
                ks = np.concatenate([known - (N - 1), known, known + (N - 1)])
                xs = np.concatenate([x[known] - stride, x[known], x[known] + stride])
            else:
                ks, xs = known, x[known]
            x[swing] = np.interp(swing, ks, xs, left=fx[swing[0]], right=fx[swing[-1]])
        elif not known.size:
            x = fx
        # swing height: clear the terrain under the foot, on an arc
        ground, _ = problem.profile(x)
        z = np.where(S[i], fh["z"][i], ground + gait.clearance + 0.02)
        feet.append((x, z))
    # body height: stance legs reach their footholds (pitch 0)
    zb = np.full(N, np.nan)
    for n in range(N):
        need = []
        for i, f in enumerate(robot.feet):
            if S[i, n]:
                dx = feet[i][0][n] - (base_x[n] + offsets[i][0])
                need.append(
                    np.sqrt(max(f.leg_length**2 - dx**2, 0.0)) + feet[i][1][n] - offsets[i][1]
                )
        if need:
            zb[n] = np.mean(need)
    known = ~np.isnan(zb)
    if not known.any():
        zb[:] = problem.ground + 0.1
    elif gait.periodic:  # flight knots: interpolate cyclically between stance heights
        idx = np.arange(N)
        xs = np.concatenate([idx[known] - (N - 1), idx[known], idx[known] + (N - 1)])
        zb = np.interp(idx, xs, np.tile(zb[known], 3))
    else:
        zb = np.interp(np.arange(N), np.flatnonzero(known), zb[known])
    q = np.tile(robot.nominal_q(), (N, 1))
    q[:, kin.base_x_index] = base_x
    q[:, kin.base_z_index] = zb
    lim = robot.limits()
    for i in range(nf):
        dx = feet[i][0] - (base_x + offsets[i][0])
        dz = feet[i][1] - (zb + offsets[i][1])
        angle = np.arctan2(dx, -dz)  # CCW from straight down
        q[:, hips[i]] = np.clip(angle, lim["q_lower"][hips[i]], lim["q_upper"][hips[i]])
    com, _ = kin.eval_com(q)
    shift = com[0, 0] - problem.start_x
    q[:, kin.base_x_index] -= shift
    com[:, 0] -= shift
    com[-1, 0] = problem.start_x + stride  # exact task value
    com[:, 1] = np.maximum(com[:, 1], problem.ground + problem.options.min_com_height)
    v = np.zeros((N, nq))
    v[1:] = np.diff(q, axis=0) / h[:, None]
    v[0] = v[-1] if gait.periodic else 0.0
    comdot = np.zeros((N, 2))
    comdot[1:] = np.diff(com, axis=0) / h[:, None]
    comdot[0] = comdot[-1] if gait.periodic else 0.0
    comdot[:, 0] = np.maximum(comdot[:, 0], 0.0)
    comdot[0, 1] = 0.0
    if gait.periodic:
        comdot[-1] = comdot[0]
    else:
        v[-1] = 0.0
        comdot[-1] = 0.0
    H, _, _ = kin.eval_angular_momentum(q, v)
    # stance feet at their footholds (linear constraints hold); swing feet
    # where the legs put them (kinematics hold), lifted to the clearance
    vals, _ = problem.feats.features(q, v)
    fk = vals[:, 3 : 3 + 2 * nf].reshape(N, nf, 2).transpose(1, 0, 2)
    r = fk.copy()
    for i in range(nf):
        r[i, S[i], 0] = fh["x"][i, S[i]]
        r[i, S[i], 1] = fh["z"][i, S[i]]
        r[i, ~S[i], 1] = np.maximum(r[i, ~S[i], 1], problem.ground + gait.clearance)
    # forces: what the guessed COM motion needs, shared by the loaded feet and
    # kept inside the friction cone (in units of m g)
    g = problem.g
    need = np.diff(comdot, axis=0) / h[:, None] / g + np.array([0.0, 1.0])
    loaded = problem.loaded
    down = loaded.sum(axis=0)
    f = np.zeros((nf, N - 1, 2))
    fz = np.clip(need[:, 1], 0.0, problem.options.max_force)
    mu = gait.friction
    for i in range(nf):
        share = np.where(loaded[i], 1.0 / np.maximum(down, 1), 0.0)
        f[i, :, 1] = share * fz
        f[i, :, 0] = np.clip(share * need[:, 0], -mu * f[i, :, 1], mu * f[i, :, 1])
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

    q = lerp(plan.q)
    com = lerp(plan.com)[:, [0, 2]]
    comdot = lerp(plan.com_velocity)[:, [0, 2]]
    same = plan.knots == N
    v = lerp(plan.v) if same else np.zeros_like(q)
    if not same:  # backward Euler, as the problem has it
        v[1:] = np.diff(q, axis=0) / h[:, None]
        comdot[1:] = np.diff(com, axis=0) / h[:, None]
    if not problem.gait.periodic:
        v[0] = v[-1] = 0.0
        comdot[0] = comdot[-1] = 0.0
    com[0, 0] = problem.start_x
    com[-1, 0] = problem.start_x + problem.gait.stride
    kin = problem.kin
    H, _, _ = kin.eval_angular_momentum(q, v)
    from footfall.nlp.legacy.problem import stance_runs

    S, fh = problem.stance, problem.footholds
    names = [f.name for f in problem.robot.feet]
    r = np.zeros((nf, N, 2))
    f = np.zeros((nf, N - 1, 2))
    mg = problem.mass * problem.g
    tm = 0.5 * (t[:-1] + t[1:])  # interval midpoints
    loaded = problem.loaded
    for i, name in enumerate(names):
        foot = plan.foot(name)
        pos = lerp(foot.position)
        r[i, :, 0], r[i, :, 1] = pos[:, 0], pos[:, 2]
        # each stance phase stands where the plan has the foot then (its mean
        # over the phase), inside the phase's segment, at the segment's height
        for run in stance_runs(S[i]):
            x = float(np.mean(pos[run, 0]))
            lo, hi = fh["x_min"][i, run[0]], fh["x_max"][i, run[0]]
            r[i, run, 0] = x if problem.flat else min(max(x, lo), hi)
        r[i, S[i], 1] = fh["z"][i, S[i]]
        ground, _ = problem.profile(r[i, :, 0])
        r[i, ~S[i], 1] = np.maximum(r[i, ~S[i], 1], ground[~S[i]] + problem.gait.clearance)
        # the force is constant over each interval of the plan: take the one
        # holding each interval's midpoint
        k = np.clip(np.searchsorted(plan.t, tm) - 1, 0, plan.knots - 2)
        f[i, :, 0] = foot.force[k, 0] / mg
        f[i, :, 1] = foot.force[k, 2] / mg
        f[i, ~loaded[i]] = 0.0
        f[i, :, 1] = np.clip(f[i, :, 1], 0.0, problem.options.max_force)
        mu = problem.gait.friction
        f[i, :, 0] = np.clip(f[i, :, 0], -mu * f[i, :, 1], mu * f[i, :, 1])
    return _assemble(problem, h, q, v, com, comdot, H, r, f)


def _assemble(problem, h, q, v, com, comdot, H, r, f) -> np.ndarray:
    """The decision vector, with Hdot the torque of the forces f [m g] at
    the feet r about the COM over each interval (eq. 12)."""
    mg = problem.mass * problem.g
    Hdot = np.zeros(len(h))
    for i in range(r.shape[0]):
        arm = r[i, :-1] - com[:-1]
        Hdot += mg * (arm[:, 1] * f[i, :, 0] - arm[:, 0] * f[i, :, 1])
    return problem.variable_vector(
        dict(h=h, q=q, v=v, com=com, comdot=comdot, H=H, Hdot=Hdot, r=r, f=f)
    )
