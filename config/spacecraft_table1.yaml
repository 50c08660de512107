# Reference satellite of the attitude paper, Table 1 (representative of Planet's SkySat).
# SI units. Rotor torques u and momenta r are about each rotor's own axis (columns of A_r).
name: table1-skysat
mass: 110.0                  # [kg] (informational)
dimensions: [0.60, 0.60, 0.95]  # [m] cuboid (informational)
J:                           # [kg m^2] platform inertia, body frame (eq. 11)
  - [8.5, 0.0, 0.0]
  - [0.0, 8.5, 0.0]
  - [0.0, 0.0, 6.0]
A_r:                         # [-] actuator Jacobian, one column per rotor axis (eq. 11)
  - [-0.68,  0.68,  0.68, -0.68]
  - [-0.68, -0.68,  0.68,  0.68]
  - [ 0.26,  0.26,  0.26,  0.26]
J_r: 0.00961                 # [kg m^2] rotor inertia (eqs. 27-28). Not in Table 1: inferred from Table 3,
                             # x-axis energy slope c = 78.0329 J/rad = 4 u_max^2 J_xx / (tau_max J_r)
r_max: 0.80                  # [N m s] maximum rotor momentum (eq. 13)
u_max: 0.06                  # [N m] maximum rotor torque (eq. 14)
