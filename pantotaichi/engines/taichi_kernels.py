"""Taichi kernels of the semi-implicit ensemble scheme (docs/scheme.md).

Twin of the numpy physics (``pantotaichi/multibody.py``, ``lumped.py``, ``contact.py``,
``dynamics.py``) and of the step in ``numpy_engine.py``; ``tests/test_taichi_engine.py``
checks parity at random states. One thread per instance; each thread runs many time
steps per launch (NOTES-API: fastest layout on the CPU), keeping the pantograph state in
registers and the beam state in instance-major ndarrays.

Compile-time constants (mesh size, pantograph geometry, masses, contact law, protocol)
come from the model and are baked into the kernels by :func:`make_kernels`; the
per-instance inputs (speed, l0, lk, kb, cb, F0s, T0, friction and roughness samples,
support group, q_c0) are kernel arguments.
"""

import taichi as ti

# per-instance design columns (see engines/taichi_engine.py: _design_matrix)
D_SPEED, D_L0, D_LK, D_KB, D_CB, D_F0, D_T0, D_T0T, D_PHI1 = range(9)
N_DESIGN = 9


def make_kernels(c: dict):
    """Build the kernels for the constants ``c`` (a dict from ``taichi_engine._constants``)."""
    real = ti.f64 if c["precision"] == "f64" else ti.f32
    NP, K = c["n_coords"], c["n_contacts"]
    WIRE, KJ, CJ = c["wire_height"], c["kj"], c["cj"]
    DS = c["mu_spacing"]
    ALPHA_R, BETA_R = c["rayleigh_alpha"], c["rayleigh_beta"]
    MULTI = c["variant"] == "multibody"
    NCH = 4 * K + 1
    FLIM = c["divergence_force"]
    # CPU: one instance per task, so every core gets work even for small ensembles (each task
    # runs thousands of steps); GPU: threads per block
    BLOCK = c.get("block_dim", 1)
    vecp = ti.types.vector(NP, real)
    veck = ti.types.vector(K, real)
    arr1 = ti.types.ndarray(dtype=real, ndim=1)
    arr2 = ti.types.ndarray(dtype=real, ndim=2)
    arr3 = ti.types.ndarray(dtype=real, ndim=3)
    iarr1 = ti.types.ndarray(dtype=ti.i32, ndim=1)

    # every constant is bound in both variants: the kernels' closures must not hold empty cells
    MASS = WEIGHT = JA = JUA = JB = JUB = SIDES = NZ = IM = None
    BS = KR = CPHI = PHI40 = KT = CT = BA = BB = 0.0
    LM = LK = LC = None
    if MULTI:
        MASS, WEIGHT = c["mass"], c["weight"]
        IM = [1.0 / m for m in MASS]
        JA, JUA, JB, JUB = c["joint_a"], c["joint_ua"], c["joint_b"], c["joint_ub"]
        BS, KR, CPHI, PHI40 = c["bs"], c["kr"], c["cphi"], c["phi40"]
        KT, CT, BA, BB = c["kt"], c["ct"], c["baum_alpha"], c["baum_beta"]
        SIDES = []   # (joint, sign, body or −1, local u_x, u_y) for both sides of every joint
        for k in range(5):
            SIDES.append((k, 1.0, int(JA[k]), float(JUA[k][0]), float(JUA[k][1])))
            SIDES.append((k, -1.0, int(JB[k]), float(JUB[k][0]), float(JUB[k][1])))
        NZ = [[False] * 12 for _ in range(10)]   # static sparsity of Φ_q
        for k, _sg, body, _ux, _uy in SIDES:
            if body >= 0:
                NZ[2 * k][3 * body] = NZ[2 * k][3 * body + 2] = True
                NZ[2 * k + 1][3 * body + 1] = NZ[2 * k + 1][3 * body + 2] = True
    else:
        LM, LK, LC = c["lmass"], c["lstiff"], c["ldamp"]

    @ti.func
    def interp(tab: ti.template(), s_inst, s):
        u = ti.min(ti.max(s / DS, 0.0), tab.shape[1] - 1.000001)
        i = ti.cast(ti.floor(u), ti.i32)
        w = u - i
        return (1.0 - w) * tab[s_inst, i] + w * tab[s_inst, i + 1], (tab[s_inst, i + 1] - tab[s_inst, i]) / DS

    @ti.func
    def uplift(des: ti.template(), run: ti.template(), s_inst, t):
        w = 1.0
        if run[3] > 0.5 and t < run[2]:     # raise phase: smoothstep ramp of the uplift
            x = ti.max(t, 0.0) / run[2]
            w = x * x * (3.0 - 2.0 * x)
        return des[s_inst, D_T0T] + w * (des[s_inst, D_T0] - des[s_inst, D_T0T])

    @ti.func
    def contact(s_inst, t, q, v, qc: ti.template(), vc: ti.template(), des: ti.template(),
                mu: ti.template(), rough: ti.template(), run: ti.template()):
        """SPEC §2.1, §2.3: forces F, friction, element and shape functions of each contact."""
        speed = des[s_inst, D_SPEED]
        LE = run[4]
        NE = qc.shape[1] // 2 - 1
        moving = t >= run[1]
        travel = speed * ti.max(t - run[1], 0.0)
        F = veck(0.0)
        fr = veck(0.0)
        muv = veck(0.0)
        sv = veck(0.0)
        wire = veck(0.0)
        el = ti.Vector([0] * K)
        nm = ti.Matrix.zero(real, K, 4)
        for i in ti.static(range(K)):
            off = 0.0
            if ti.static(MULTI):
                off = (2 * i - 1) * des[s_inst, D_L0]
            s = run[0] + travel + off
            e = ti.min(ti.max(ti.cast(ti.floor(s / LE), ti.i32), 0), NE - 1)
            xi = s / LE - e
            n0 = 1 - 3 * xi**2 + 2 * xi**3
            n1 = LE * (xi - 2 * xi**2 + xi**3)
            n2 = 3 * xi**2 - 2 * xi**3
            n3 = LE * (-xi**2 + xi**3)
            b = 2 * e
            yc = n0 * qc[s_inst, b] + n1 * qc[s_inst, b + 1] + n2 * qc[s_inst, b + 2] + n3 * qc[s_inst, b + 3]
            r, slope = interp(rough, s_inst, s)
            ys = q[0]
            vs = v[0]
            if ti.static(MULTI):
                ys = q[12 + i]
                vs = v[12 + i]
            delta = ys - (WIRE + yc + r)
            f = KJ * delta
            if ti.static(CJ > 0):
                ycd = (n0 * vc[s_inst, b] + n1 * vc[s_inst, b + 1] + n2 * vc[s_inst, b + 2]
                       + n3 * vc[s_inst, b + 3])
                if moving:
                    d0 = -6 * xi + 6 * xi**2
                    d1 = LE * (1 - 4 * xi + 3 * xi**2)
                    d2 = 6 * xi - 6 * xi**2
                    d3 = LE * (-2 * xi + 3 * xi**2)
                    ycd += speed / LE * (d0 * qc[s_inst, b] + d1 * qc[s_inst, b + 1] + d2 * qc[s_inst, b + 2]
                                         + d3 * qc[s_inst, b + 3]) + speed * slope
                f += CJ * (vs - ycd)
            fi = 0.0
            if delta > 0:
                fi = ti.max(f, 0.0)
            m, mslope_ = interp(mu, s_inst, s)
            F[i] = fi
            wire[i] = WIRE + yc + r
            muv[i] = m
            sv[i] = s
            if moving:
                fr[i] = m * fi
            el[i] = e
            nm[i, 0], nm[i, 1], nm[i, 2], nm[i, 3] = n0, n1, n2, n3
        return F, fr, el, nm, muv, sv, wire

    @ti.func
    def rot(phi, ux, uy):
        cph, sph = ti.cos(phi), ti.sin(phi)
        return cph * ux - sph * uy, sph * ux + cph * uy, -sph * ux - cph * uy, cph * ux - sph * uy

    @ti.func
    def panto_acc(s_inst, t, q, v, F, fr, des: ti.template(), run: ti.template()):
        """q̈_p: multibody reduced multiplier system (SPEC §2.1) or the lumped chain (SPEC §6)."""
        acc = vecp(0.0)
        if ti.static(MULTI):
            l0, lk, kb, cb, f0 = (des[s_inst, D_L0], des[s_inst, D_LK], des[s_inst, D_KB],
                                  des[s_inst, D_CB], des[s_inst, D_F0])
            c4, s4 = ti.cos(q[11]), ti.sin(q[11])
            fn1 = f0 + kb * (q[10] - l0 * s4 + lk + BS - q[12]) + cb * (v[10] - l0 * c4 * v[11] - v[12])
            fn2 = f0 + kb * (q[10] + l0 * s4 + lk + BS - q[13]) + cb * (v[10] + l0 * c4 * v[11] - v[13])
            m_r = KR * (q[11] - PHI40) + CPHI * v[11]
            Q = vecp(WEIGHT)
            Q[2] += uplift(des, run, s_inst, t) - KT * (q[2] - des[s_inst, D_PHI1]) - CT * v[2]
            Q[8] += m_r
            Q[10] -= fn1 + fn2
            Q[11] += l0 * c4 * (fn1 - fn2) + fr[0] * (q[12] - q[10]) + fr[1] * (q[13] - q[10]) - m_r
            Q[12] += fn1 - F[0]
            Q[13] += fn2 - F[1]
            jac = ti.Matrix.zero(real, 10, 12)
            phi = ti.Vector.zero(real, 10)
            gam = ti.Vector.zero(real, 10)
            for js in ti.static(SIDES):
                k, sg, body, ux, uy = ti.static(js[0], js[1], js[2], js[3], js[4])
                if ti.static(body < 0):
                    phi[2 * k] += sg * ux
                    phi[2 * k + 1] += sg * uy
                else:
                    if ti.static(True):
                        i = ti.static(3 * body)
                        rx, ry, dx, dy = rot(q[i + 2], ux, uy)
                        phi[2 * k] += sg * (q[i] + rx)
                        phi[2 * k + 1] += sg * (q[i + 1] + ry)
                        jac[2 * k, i] += sg
                        jac[2 * k + 1, i + 1] += sg
                        jac[2 * k, i + 2] += sg * dx
                        jac[2 * k + 1, i + 2] += sg * dy
                        w2 = v[i + 2] * v[i + 2]
                        gam[2 * k] += sg * rx * w2
                        gam[2 * k + 1] += sg * ry * w2
            a_mat = ti.Matrix.zero(real, 10, 10)
            rhs = ti.Vector.zero(real, 10)
            for r in ti.static(range(10)):     # only the statically non-zero entries of Φ_q
                pd = 0.0
                for j in ti.static(range(12)):
                    if ti.static(NZ[r][j]):
                        pd += jac[r, j] * v[j]
                        rhs[r] += jac[r, j] * Q[j] * IM[j]
                rhs[r] -= gam[r] - 2 * BA * pd - BB * BB * phi[r]
                for r2 in ti.static(range(r + 1)):
                    sm = 0.0
                    for j in ti.static(range(12)):
                        if ti.static(NZ[r][j] and NZ[r2][j]):
                            sm += jac[r, j] * jac[r2, j] * IM[j]
                    a_mat[r, r2] = sm
            lam = chol_solve10(a_mat, rhs)
            for j in ti.static(range(12)):
                sm = Q[j]
                for r in ti.static(range(10)):
                    if ti.static(NZ[r][j]):
                        sm -= jac[r, j] * lam[r]
                acc[j] = sm * IM[j]
            acc[12] = Q[12] * IM[12]
            acc[13] = Q[13] * IM[13]
        else:
            up = uplift(des, run, s_inst, t)
            s1 = LK[0] * (q[0] - q[1] - des[s_inst, D_L0]) + LC[0] * (v[0] - v[1])
            s2 = LK[1] * (q[1] - q[2] - des[s_inst, D_LK]) + LC[1] * (v[1] - v[2])
            s3 = LK[2] * (q[2] - des[s_inst, D_KB]) + LC[2] * v[2]
            acc[0] = (-F[0] - s1) / LM[0]
            acc[1] = (s1 - s2) / LM[1]
            acc[2] = (s2 - s3 + up) / LM[2]
        return acc

    @ti.func
    def chol_solve10(a, b):
        """Solve the SPD 10x10 system (lower triangle of ``a`` filled) by Cholesky."""
        L = ti.Matrix.zero(real, 10, 10)
        for i in ti.static(range(10)):
            for j in ti.static(range(i + 1)):
                sm = a[i, j]
                for k in ti.static(range(j)):
                    sm -= L[i, k] * L[j, k]
                if ti.static(i == j):
                    L[i, i] = ti.sqrt(sm)
                else:
                    L[i, j] = sm / L[j, j]
        y = ti.Vector.zero(real, 10)
        for i in ti.static(range(10)):
            sm = b[i]
            for k in ti.static(range(i)):
                sm -= L[i, k] * y[k]
            y[i] = sm / L[i, i]
        x = ti.Vector.zero(real, 10)
        for ii in ti.static(range(10)):
            i = ti.static(9 - ii)
            sm = y[i]
            for k in ti.static(range(i + 1, 10)):
                sm -= L[k, i] * x[k]
            x[i] = sm / L[i, i]
        return x

    @ti.func
    def band_solve(fac: ti.template(), g, x: ti.template(), s_inst):
        """In-place solve of L Lᵀ x = b with L in scipy lower band form fac[g, k, j] = L[j+k, j],
        except the diagonal row, which holds 1/L[j, j] (multiplications instead of divisions)."""
        ND = x.shape[1]
        for j in range(ND):
            sm = x[s_inst, j]
            for k in ti.static(range(1, 4)):
                if j - k >= 0:
                    sm -= fac[g, k, j - k] * x[s_inst, j - k]
            x[s_inst, j] = sm * fac[g, 0, j]
        for jj in range(ND):
            j = ND - 1 - jj
            sm = x[s_inst, j]
            for k in ti.static(range(1, 4)):
                if j + k < ND:
                    sm -= fac[g, k, j] * x[s_inst, j + k]
            x[s_inst, j] = sm * fac[g, 0, j]

    @ti.func
    def band_mv(band: ti.template(), g, x: ti.template(), s_inst, i):
        """(A x)_i for symmetric A in lower band storage band[g, k, j]."""
        ND = x.shape[1]
        sm = band[g, 0, i] * x[s_inst, i]
        for k in ti.static(range(1, 4)):
            if i - k >= 0:
                sm += band[g, k, i - k] * x[s_inst, i - k]
            if i + k < ND:
                sm += band[g, k, i] * x[s_inst, i + k]
        return sm

    @ti.func
    def scatter(x: ti.template(), s_inst, el, nm, F, scale):
        for i in ti.static(range(K)):
            for j in ti.static(range(4)):
                x[s_inst, 2 * el[i] + j] += scale * nm[i, j] * F[i]

    @ti.func
    def load_vec(a: ti.template(), s_inst):
        return vecp([a[s_inst, j] for j in ti.static(range(NP))])

    @ti.kernel
    def advance(n_steps: ti.i32, step0: ti.i32, t_start: real, dt: real, rec_every: ti.i32,
                snap_every: ti.i32, sample0: ti.i32, snap0: ti.i32, stride: ti.i32,
                qp: arr2, vp: arr2, qc: arr2, vc: arr2, qc0: arr2, w: arr2, x: arr2,
                des: arr2, mu: arr2, rough: arr2, group: iarr1, sfac: arr3, kband: arr3,
                mband: arr3, mfac: arr3, dead: iarr1, out: arr3, snap: arr3, run: arr1):
        """Advance every live instance by ``n_steps`` IMEX steps and record samples."""
        ND = qc.shape[1]
        NNODE = ND // 2
        # Taichi's CPU backend hands out the outer range in blocks of several hundred
        # iterations, so a small ensemble would run on one core: spread the instances over
        # a range ``stride`` times longer (only every stride-th iteration works).
        ti.loop_config(block_dim=BLOCK)
        for tid in range(qp.shape[0] * stride):
            s_inst = tid // stride
            if tid % stride == 0 and dead[s_inst] == 0:
                q = load_vec(qp, s_inst)
                v = load_vec(vp, s_inst)
                g = group[s_inst]
                cw = 0.5 * dt * BETA_R + 0.25 * dt * dt
                for kk in range(n_steps):
                    if dead[s_inst] == 0:
                        step = step0 + kk
                        t = t_start + step * dt
                        # two stages in a runtime loop: contact and panto_acc are inlined once
                        a1 = vecp(0.0)
                        F1 = veck(0.0)
                        Fn = veck(0.0)
                        e1 = ti.Vector([0] * K)
                        n1 = ti.Matrix.zero(real, K, 4)
                        q2 = q
                        v2 = v
                        wire_o = veck(0.0)
                        mu_o = veck(0.0)
                        s_o = veck(0.0)
                        for stage in range(2):
                            ts = t + stage * dt
                            qs = q
                            vs = v
                            if stage == 1:
                                qs = q2
                                vs = v2
                            F, fr, el, nm, muv, sv, wire = contact(s_inst, ts, qs, vs, qc, vc, des, mu, rough, run)
                            a = panto_acc(s_inst, ts, qs, vs, F, fr, des, run)
                            if stage == 0:
                                # beam: S v2 = (1 − α h/2) M v − K[(β h/2 + h²/4) v + h (q − q0)] + h Q¹
                                for i in range(ND):
                                    w[s_inst, i] = cw * vc[s_inst, i] + dt * (qc[s_inst, i] - qc0[s_inst, i])
                                for i in range(ND):
                                    x[s_inst, i] = ((1.0 - 0.5 * ALPHA_R * dt) * band_mv(mband, 0, vc, s_inst, i)
                                                    - band_mv(kband, g, w, s_inst, i))
                                scatter(x, s_inst, el, nm, F, dt)
                                band_solve(sfac, g, x, s_inst)
                                for i in range(ND):
                                    qc[s_inst, i] += 0.5 * dt * (vc[s_inst, i] + x[s_inst, i])
                                    vc[s_inst, i] = x[s_inst, i]
                                    x[s_inst, i] = 0.0
                                a1, F1, e1, n1 = a, F, el, nm
                                q2 = q + dt * v
                                v2 = v + dt * a
                            else:
                                q += 0.5 * dt * (v + v2)
                                v += 0.5 * dt * (a1 + a)
                                # velocity correction v_c += h/2 M⁻¹ (Q² − Q¹)
                                scatter(x, s_inst, el, nm, F, 1.0)
                                scatter(x, s_inst, e1, n1, F1, -1.0)
                                band_solve(mfac, 0, x, s_inst)
                                Fn, wire_o, mu_o, s_o = F, wire, muv, sv
                        bad = 0
                        for i in range(ND):
                            vc[s_inst, i] += 0.5 * dt * x[s_inst, i]
                        for j in ti.static(range(NP)):
                            if not (ti.abs(q[j]) < 1e6 and ti.abs(v[j]) < 1e9):   # also catches NaN
                                bad = 1
                        for i in ti.static(range(K)):
                            if not (Fn[i] < FLIM):
                                bad = 1
                        if not (ti.abs(qc[s_inst, NNODE]) < 1.0):
                            bad = 1
                        if bad == 1:
                            dead[s_inst] = step + 2     # 1 + index of the step that failed
                        elif (step + 1) % rec_every == 0:
                            sample = (step + 1) // rec_every
                            # outputs at the new state: the beam is already final at stage 2, so
                            # only the strip heights change (the damped law needs the full call)
                            Fo = veck(0.0)
                            muo, so = mu_o, s_o
                            if ti.static(CJ > 0):
                                Fo, fro_, elo_, nmo_, muo, so, wo_ = contact(s_inst, t + dt, q, v, qc, vc, des,
                                                                             mu, rough, run)
                            else:
                                for i in ti.static(range(K)):
                                    ys = q[0]
                                    if ti.static(MULTI):
                                        ys = q[12 + i]
                                    Fo[i] = ti.max(KJ * (ys - wire_o[i]), 0.0)
                            r = sample - sample0
                            for i in ti.static(range(K)):
                                out[s_inst, r, i] = Fo[i]
                                if ti.static(MULTI):
                                    out[s_inst, r, K + 1 + i] = q[12 + i]
                                else:
                                    out[s_inst, r, K + 1 + i] = q[0]
                                out[s_inst, r, 2 * K + 1 + i] = so[i]
                                out[s_inst, r, 3 * K + 1 + i] = muo[i]
                            if ti.static(MULTI):
                                out[s_inst, r, K] = q[11]
                            else:
                                out[s_inst, r, K] = 0.0
                            if snap_every > 0 and sample % snap_every == 0:
                                for nd in range(NNODE):
                                    snap[s_inst, sample // snap_every - snap0, nd] = qc[s_inst, 2 * nd]
                for j in ti.static(range(NP)):
                    qp[s_inst, j] = q[j]
                    vp[s_inst, j] = v[j]

    @ti.kernel
    def evaluate(t: real, qp: arr2, vp: arr2, qc: arr2, vc: arr2, des: arr2, mu: arr2, rough: arr2,
                 acc: arr2, force: arr2, load: arr2, run: arr1):
        """Right-hand-side pieces at given states (for the parity test with the numpy RHS)."""
        ND = qc.shape[1]
        for s_inst in range(qp.shape[0]):
            q = load_vec(qp, s_inst)
            v = load_vec(vp, s_inst)
            F, fr, el, nm, mue_, se_, we_ = contact(s_inst, t, q, v, qc, vc, des, mu, rough, run)
            a = panto_acc(s_inst, t, q, v, F, fr, des, run)
            for j in ti.static(range(NP)):
                acc[s_inst, j] = a[j]
            for i in ti.static(range(K)):
                force[s_inst, i] = F[i]
            for i in range(ND):
                load[s_inst, i] = 0.0
            scatter(load, s_inst, el, nm, F, 1.0)

    return {"advance": advance, "evaluate": evaluate, "n_channels": NCH, "real": real}
