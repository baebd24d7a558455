# A VARIANT of SCalf, not a real machine: the same trunk, supply and front legs as SCalf
# (config/scalf.yaml), with hind legs 8 % shorter and lighter whose knees bend the other way
# (backward-pointing hind knees, the hind knee cylinder mounted mirrored on the thigh), and legs
# named fl/fr/hl/hr. It exists to show and to test that the robot is data: the package has no
# leg name, no leg count beyond the paper's four and no identical-legs assumption in code
# (docs/robots.md). Its figures are the model's and the twin's, not a machine's.
/**:
  ros__parameters:
    # Default gait: paper Table 4 (velocity 1 m/s).
    step_length: 0.25        # S, m
    gait_cycle: 0.5          # T, s
    step_height: 0.08        # H, m
    standing_height: 0.6     # H0, m
    duty_cycle: 0.5          # beta (the table's "gait cycle beta" is a typo)
    support_model: trunk     # the whole robot's motion (docs/model.md); the paper's 4 x one leg would hide the hind legs
    # How a walk starts from standing: its stride grows from stepping in place over this many
    # cycles, in [0, 3] (0: the full stride from the first step, as the paper's trot). A free base
    # in a long-flight trot needs a ramp (docs/physics.md): 3 walks what 0 falls in.
    start_cycles: 0.0

    robot:
      gravity: 9.81                  # m/s^2
      body_mass: 200.0               # M, kg (Sec. 2 and 5)
      hip_offset_x: 0.68             # |x| of each hip in the body frame {O_b}, m (Sec. 5)
      hip_offset_z: -0.15            # z of each hip in {O_b}, m (Sec. 5; no effect while a = 0)
      body_acceleration: 0.0         # a, m/s^2: V = [M a, M g, 0] (Sec. 4 sets a = 0)
      # The foot is a sphere of this radius at the shank's end (not in the paper). It rolls
      # as the shank turns through a stance, so the trunk travels S plus r times that
      # turn a step (the `trunk` model's velocity law, docs/model.md); the twin's foot.
      foot_radius: 0.02              # r, m
      leg_names: [fl, fr, hl, hr]
      # Which legs are in front (hip at +hip_offset_x) and the trot pairs' phase offsets
      # (fraction of a cycle; the diagonal pairs FL with HR and FR with HL half a cycle later).
      front_legs: [fl, fr]
      phase_offsets: [0.0, 0.5, 0.5, 0.0]
      # Where each leg's knee points (the IK branch): forward is Eq. 2's theta2 in [0, pi].
      knees: [forward, forward, backward, backward]
      # The leg whose energy the `paper` support model counts four times and the reports show
      # (Sec. 5 reports the RF leg): any name of leg_names.
      reference_leg: fl
      joint_names: [hip_pitch, knee_pitch]

      leg:                           # Table 1 (inertias about each link's COM, see docs/errata.md)
        hip_length: 0.045            # l0, m (45 mm)
        thigh_length: 0.451          # l1, m (451.00 mm)
        shank_length: 0.405          # l2, m (405.00 mm)
        thigh_mass: 4.10             # m1, kg
        shank_mass: 2.24             # m2, kg
        thigh_com_distance: 0.21043  # l_m1, m (210.43 mm)
        shank_com_distance: 0.2272   # l_m2, m (227.20 mm)
        thigh_com_angle: 0.037       # epsilon1, rad
        shank_com_angle: -0.083      # epsilon2, rad
        thigh_inertia: 0.178         # I1 about the thigh COM, kg m^2
        shank_inertia: 0.057         # I2 about the shank COM, kg m^2

      # The hind legs: what differs from robot.leg and robot.actuator above (the rest is the
      # same). 8 % shorter links, lighter, inertias scaled by mass x length^2.
      hind:
        leg:
          thigh_length: 0.415          # l1, m
          shank_length: 0.373          # l2, m
          thigh_mass: 3.60             # m1, kg
          shank_mass: 1.95             # m2, kg
          thigh_com_distance: 0.1936   # l_m1, m
          shank_com_distance: 0.2090   # l_m2, m
          thigh_inertia: 0.132         # I1 about the thigh COM, kg m^2
          shank_inertia: 0.042         # I2 about the shank COM, kg m^2

      actuator:                      # Table 2, Fig. 5; index 0 = hip pitch, 1 = knee pitch
        mount_a: [0.28926, 0.28926]  # a_i, m (289.26 mm, 289.26 mm)
        mount_b: [0.05687, 0.05689]  # b_i, m (56.87 mm, 56.89 mm)
        # e1..e4 as printed in Table 2, in the unit of `angle_unit` ("degrees" as its header
        # says, which fits the published tables; "radians" is the other reading).
        angles: [0.094, 0.96, 0.14, 0.041]
        angle_unit: degrees
        # Cylinder stroke, m (not in the paper: chosen to hold every gait of Sec. 5 with a margin,
        # inside the geometric range |a - b| .. a + b of Eq. 36).
        stroke_min: [0.300, 0.245]
        stroke_max: [0.345, 0.320]
        names: [hip_cylinder, knee_cylinder]   # actuator name = "<leg>_<name>"
        # The load cell's full scale (not in the paper): a reading beyond it is not a force and
        # is rejected. What a cylinder can push or pull follows from robot.hydraulics below
        # (p_s A_A - p_t A_B and p_s A_B - p_t A_A); a sample beyond that but inside the range
        # is analysed and counted as "force beyond supply" (docs/hydraulics.md).
        force_sensor_range: [50000.0, 50000.0]   # N
        # The largest piston speed the servo valve gives (docs/limits.md).
        max_velocity: [1.0, 1.0]         # m/s

      # The hydraulic supply and the cylinders' chambers (not in the paper; docs/hydraulics.md
      # gives the reasons). They set the force limits of every cylinder and the supply side of
      # the energy: what the pump pays.
      hydraulics:
        supply_mode: pressure_compensated   # or fixed_displacement, load_sensing
        supply_pressure: 21000000.0  # p_s, Pa (21 MPa)
        return_pressure: 500000.0    # p_t, Pa (0.5 MPa)
        piston_diameter: [0.040, 0.040]      # bore, m (hip, knee): A_A
        rod_diameter: [0.022, 0.022]         # m: A_B = pi/4 (bore^2 - rod^2)
        leakage_flow: [5.0e-06, 5.0e-06]     # each servo valve's internal leakage at p_s, m^3/s
        pump_flow: 0.001             # fixed_displacement: the pump's constant flow, m^3/s (60 L/min)
        load_sensing_margin: 2000000.0       # load_sensing: p_s(t) above the highest load, Pa
        load_sensing_min_pressure: 5000000.0 # load_sensing: never below, Pa
        pump_efficiency: 0.85        # shaft power = hydraulic power / this

      limits:                        # what a real trot may ask of the leg (docs/limits.md)
        max_joint_speed: 15.0        # |theta_dot|, rad/s (Sec. 5's gaits need at most 9)
        min_swing_time: 0.1          # (1 - beta) T, s: the shortest swing the robot can follow
        min_swing_setpoints: 10      # setpoints a swing must span at the publisher's rate

      friction:                      # Eq. 35 (Nissing), parameters of Polzer et al.
        viscous_extend: 220.0        # B+, N s/m   (x_p' > 0)
        coulomb_extend: 50.0         # Fc0+, N
        static_extend: 30.0          # Fs0+, N
        stribeck_velocity_extend: 0.015   # Cs+, m/s
        viscous_retract: 180.0       # B-, N s/m   (x_p' < 0)
        coulomb_retract: 50.0        # Fc0-, N
        static_retract: 20.0         # Fs0-, N
        stribeck_velocity_retract: 0.007  # Cs-, m/s

    # The MuJoCo physics twin (scalf_physics_sim, scalf-energy simulate; docs/physics.md). None
    # of these are in the paper: each is a documented choice.
    physics:
      base: rig                      # "rig": x slide, z slide, pitch hinge (a planarizer); "free": 6 DoF
      timestep: 0.0005               # MuJoCo step, s
      control_rate: 1000.0           # controller and sensor rate, Hz (a multiple of 1/timestep)
      body_size: [1.50, 0.40, 0.20]  # trunk box (x, y, z), m: its inertia is a uniform box of body_mass
      hip_offset_y: 0.20             # |y| of each hip (left legs +y, REP-103), m
      # The rolling hip's link l0 (a 3-DoF leg): MuJoCo needs a mass on every moving body. The
      # paper counts the hip in the trunk; this much of body_mass moves with the roll, kg.
      hip_link_mass: 0.5
      left_legs: [fl, hl]            # legs on the +y side
      foot_friction: 0.8             # Coulomb coefficient foot-ground
      contact_time_constant: 0.004   # contact softness (MuJoCo solref), s
      contact_damping_ratio: 1.0     # (MuJoCo solref)
      kp: [3000.0, 3000.0]           # joint PD stiffness (hip, knee), N m/rad
      kd: [100.0, 100.0]             # joint PD damping (hip, knee), N m s/rad: ~critical for the leg
      feedforward_gain: 1.0          # share of the bus's feed-forward torque the servo loops add:
                                     # 1 all of it, 0 position loops alone (config/twins/position_loops.yaml)
      setpoint_hold: 0.05            # a setpoint is extrapolated this long, then held, s
      setpoint_delay: 0.01           # setpoints are played back this late (a jitter buffer), s
      fall_height: 0.35              # trunk below this height (m) ...
      fall_pitch: 0.6                # ... or pitched/rolled more than this (rad) is a fall
      # The free base's balance controller (physics/balance.py, docs/physics.md): the robot's
      # reactive layer on its rolling hips, under the bus's trot. Read only with base: free.
      balance:
        roll_stiffness: 8000.0       # N m/rad: the trunk's roll spring, shared by the stance legs
        roll_damping: 800.0          # N m s/rad
        foot_placement: capture_point  # the swing feet's lateral law: capture_point, y = v_y sqrt(z_c/g),
                                     # or raibert, y = v_y T_st / 2 (the law until 2026-12-25); each + the gain below
        lateral_velocity_gain: 0.0   # s: k_v, velocity feedback added to the law (raibert needs 0.2)
        yaw_gain: 0.0                # m of lateral foot offset (front vs hind) per rad of heading
                                     # (0.2 until 2026-12-25: the strides below steer instead)
        yaw_rate_gain: 0.04          # m per rad/s
        stride_yaw_gain: 0.5         # 1/rad: the outer legs' steps longer, the inner shorter, per rad of heading
        stride_yaw_rate_gain: 0.1    # s/rad: the same per rad/s of yaw rate
        stance_damping: 100.0        # N m s/rad: a stance rolling hip keeps its position loop's damping (kd)

    # Parameter studies (scalf-energy optimize): the search box of the gait. step_height's lower
    # bound is the obstacle clearance the robot must keep.
    optimize:
      step_length: [0.05, 0.60]      # m
      gait_cycle: [0.30, 1.20]       # s
      step_height: [0.04, 0.20]      # m
      standing_height: [0.50, 0.70]  # m
      duty_cycle: [0.20, 0.80]
