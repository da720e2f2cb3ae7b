"""Index layout of the flat float64 arrays the numba kernels work on.

One closed loop (plant + friction + sensors + controller) is described by two arrays:

* ``state`` (length :data:`N_STATE`): everything that changes over time;
* ``params`` (length :data:`N_PARAMS`): everything fixed during an episode.

The names below are module-level integers, which numba freezes as compile-time
constants, so indexing by name costs nothing in the kernels.  Batches are 2-D arrays
with one row per loop.
"""

# ---- state -------------------------------------------------------------------------
X_M = 0  # motor/screw side position [mm] (table-equivalent; the encoder sits here)
V_M = 1  # motor side velocity [mm/s]
X_T = 2  # table position [mm]
V_T = 3  # table velocity [mm/s]
TIME = 4  # simulated time [s]
END_STOP = 5  # 1.0 once the table has hit an end stop
FRICTION_NM = 6  # table friction force after the last sub-step [Nm]
COUPLING_NM = 7  # nut force between motor side and table [Nm]
FT0 = 8  # table friction model state, N_FRICTION_STATE slots
N_FRICTION_STATE = 40
FB0 = FT0 + N_FRICTION_STATE  # bearing (motor side) Dahl friction state, 2 slots
X_MEAS = FB0 + 2  # encoder position [mm]
X_MEAS_PREV = X_MEAS + 1
V_MEAS = X_MEAS + 2  # encoder-derived (optionally filtered) velocity [mm/s]
V_MEAS_PREV = X_MEAS + 3
U_PENDING = X_MEAS + 4  # torque computed but not yet applied (one-sample delay)
U_APPLIED = X_MEAS + 5  # torque acting on the plant during the last period [Nm]
U_BASE = X_MEAS + 6  # reference controller output before the residual [Nm]
INT_V = X_MEAS + 7  # velocity-loop integrator [Nm]
INT_X = X_MEAS + 8  # outer-loop integrator (PI-PI) [mm/s]
V_CMD = X_MEAS + 9  # velocity reference from the outer loop [mm/s]
SATURATED = X_MEAS + 10  # 1.0 if the last command was clipped to the torque limit
# FFFO: observer copy driven by the P-loop output, and nominal model driven by the encoder
FO_Z1 = X_MEAS + 11
FO_Z1R = X_MEAS + 12
FO_DIR = X_MEAS + 13
FO_FHAT = X_MEAS + 14  # observed friction fed forward [Nm]
FN_Z1 = X_MEAS + 15
FN_Z1R = X_MEAS + 16
FN_DIR = X_MEAS + 17
FN_F = X_MEAS + 18  # nominal friction at the measured velocity [Nm]
FO_RESID = X_MEAS + 19  # friction residual f of seed eq. 18 [Nm]
SENSOR_READY = X_MEAS + 20  # 1.0 once the encoder has been read once
X_REF_PREV = X_MEAS + 21  # position reference of the previous period [mm]
N_STATE = X_REF_PREV + 1

# ---- params ------------------------------------------------------------------------
AXIS_KIND = 0  # 0 rigid, 1 two-mass with backlash
M_MOTOR = 1  # motor+screw inertia [Nm s^2/mm]
M_TABLE = 2  # table inertia [Nm s^2/mm]
K_SCREW = 3  # nut/screw axial stiffness [Nm/mm]
C_SCREW = 4  # nut/screw damping [Nm s/mm]
BACKLASH = 5  # total dead zone [mm]
VISC_T = 6  # viscous friction on the table [Nm s/mm]
VISC_M = 7  # viscous friction on the motor side [Nm s/mm]
U_MAX = 8  # torque limit [Nm]
X_MIN = 9  # end stops [mm]
X_MAX = 10
N_SUB = 11  # plant sub-steps per control period
TS = 12  # control period [s]
V_MAX = 13  # max axis speed, limits the velocity reference [mm/s]
FB_FC = 14  # bearing Dahl friction level [Nm] (0 disables)
FB_SIGMA = 15  # bearing Dahl stiffness [Nm/mm]
ENC_RES = 16  # encoder resolution [mm/count], 0 = no quantization
VEL_TAU = 17  # velocity filter time constant [s], 0 = raw difference
DELAY = 18  # 1.0 = one-sample computation delay
NOISE_STD = 19  # encoder noise standard deviation [mm]
CTRL = 20  # 0 none, 1 P-PI, 2 PI-PI, 3 P-PI-FFFO
KP = 21  # velocity-loop proportional gain [Nm/(mm/s)]
KI = 22  # velocity-loop integral gain [Nm/mm]
PGAIN = 23  # position-loop gain [1/s]
IGAIN = 24  # position-loop integral gain [1/s^2] (PI-PI)
ANTIWINDUP = 25  # 1.0 = conditional integration while saturated
N_M = 26  # FFFO nominal inertia [Nm s^2/mm]
N_FC = 27  # FFFO nominal 2SEP parameters
N_FS = 28
N_VS = 29
N_DELTA = 30
N_K = 31
N_B = 32
N_F_TAU = 33  # FFFO residual low-pass time constant [s] (0 = unfiltered)
N_C = 34  # FFFO nominal viscous damping [Nm s/mm]
FP0 = 40  # table friction model parameters, N_FRICTION_PARAMS slots; FP0 holds the model id
N_FRICTION_PARAMS = 40
N_PARAMS = FP0 + N_FRICTION_PARAMS

CTRL_NONE, CTRL_PPI, CTRL_PIPI, CTRL_FFFO = 0, 1, 2, 3
AXIS_RIGID, AXIS_TWO_MASS = 0, 1
