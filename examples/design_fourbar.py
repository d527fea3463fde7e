"""Design of the four-bar frame (docs/parameters.md): choose the rod pivot B and rod length c
so that the panhead pivot E moves nearly vertically (SPEC §6 (a)).

    python examples/design_fourbar.py

Lower arm a, upper arm b and extension d are fixed choices; Nelder–Mead minimises the
horizontal excursion of E over lower-arm angles 20–60°. The result, rounded, is in
``pantotaichi/params.py`` (rod_pivot_x, rod_pivot_y, rod_length).
"""
import numpy as np
from scipy.optimize import minimize, brentq
a, b, d = 1.30, 1.55, 0.22   # lower arm A->C, upper arm C->E, extension C->D
def config(phi1, B, c):
    A = np.zeros(2)
    C = A + a*np.array([np.cos(phi1), np.sin(phi1)])
    # find phi3 with |D - B| = c, D = C - d*(cos phi3, sin phi3), phi3 in (pi/2, pi)
    def f(p3):
        D = C - d*np.array([np.cos(p3), np.sin(p3)])
        return np.linalg.norm(D-B) - c
    ps = np.linspace(np.pi/2-0.6, np.pi+0.3, 400)
    fs = [f(p) for p in ps]
    roots=[]
    for i in range(len(ps)-1):
        if fs[i]*fs[i+1] < 0: roots.append(brentq(f, ps[i], ps[i+1]))
    if not roots: return None
    p3 = roots[0]
    E = C + b*np.array([np.cos(p3), np.sin(p3)])
    return p3, E
def cost(z):
    B = np.array([z[0], z[1]]); c = z[2]
    xs=[]; ys=[]
    for phi1 in np.linspace(np.radians(20), np.radians(60), 15):
        r = config(phi1, B, c)
        if r is None: return 1e3
        xs.append(r[1][0]); ys.append(r[1][1])
    ys=np.array(ys); xs=np.array(xs)
    if np.any(np.diff(ys) <= 0): return 1e3
    return np.ptp(xs) 
best=None
for bx in [-0.3,-0.1,0.1,0.3]:
  for by in [-0.3,-0.1,0.1]:
    for c in [1.0,1.2,1.4]:
        r = minimize(cost, [bx,by,c], method='Nelder-Mead', options=dict(maxiter=2000, xatol=1e-5, fatol=1e-7))
        if best is None or r.fun < best.fun: best = r
print(best.x, best.fun)
B = best.x[:2]; c = best.x[2]
for phi1 in np.linspace(np.radians(15), np.radians(65), 11):
    p3, E = config(phi1, B, c)
    print(f"phi1={np.degrees(phi1):5.1f} phi3={np.degrees(p3):6.1f} E=({E[0]:.4f},{E[1]:.4f})")
