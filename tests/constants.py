"""Reference constants of the test suite, typed in once: the paper's vehicle (its Table 1)
and the physical constants it uses, SI units. Nothing here imports jaxsusp.

The tests' independent references (SciPy, NumPy, closed forms) take their numbers from
here, so that the package's own defaults (`jaxsusp.QuarterCar.paper_table1`) are checked
against them rather than copied from them.
"""

# Air and gravity
P_A = 1.0e5  # atmospheric pressure, Pa
G = 9.81  # gravitational acceleration, m/s²
N = 1.4  # polytropic index (adiabatic)
R_GAS = 287.05  # specific gas constant of air, J/(kg K)
T_0 = 293.15  # gas temperature at rest, K
RHO_ANR = 1.185  # ISO 8778 reference air density, kg/m³
T_ANR = 293.15  # ISO 8778 reference temperature, K

# The paper's quarter car (Table 1)
M_S = 285.0  # sprung mass, kg
M_U = 50.0  # unsprung mass, kg
K_T = 80000.0  # tyre stiffness, N/m
H_0 = 0.165  # trim height, m
A_0 = 0.01667  # effective area at h_0, m²
ALPHA = -0.1138  # dA_e/dh at h_0, m
V_SLOPE = 0.01686  # dV_1/dh at h_0 (the paper's v), m²
V_10 = 0.00292  # spring volume at h_0, m³
V_20 = 0.012  # reservoir volume, m³

# The orifice of eq. 21: R_F = (1 - b*) / (rho_ANR C); the paper's pair (C, R_F)
B_STAR = 0.9526  # secant factor b*
C_PAPER = 5e-9  # sonic conductance, m³/(s Pa)
R_F_PAPER = 8e6  # linear resistance, Pa/(kg/s)

TABLE1 = dict(
    P_A=P_A,
    g=G,
    n=N,
    R=R_GAS,
    T_0=T_0,
    rho_ANR=RHO_ANR,
    T_ANR=T_ANR,
    h_0=H_0,
    A_0=A_0,
    alpha=ALPHA,
    v=V_SLOPE,
    V_10=V_10,
    V_20=V_20,
    m_s=M_S,
    m_u=M_U,
    k_t=K_T,
)
"""Table 1 by `jaxsusp.QuarterCar` field name (A_0, alpha, v, V_10: the spring at h_0)."""
