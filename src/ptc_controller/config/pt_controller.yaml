# Parameters of the prescribed-time controller (ros2 run ptc_controller pt_controller
#   --ros-args --params-file $(ros2 pkg prefix ptc_controller)/share/ptc_controller/config/pt_controller.yaml)
# The law's values are the paper's Sec. 6.  Every value is range-checked; a bad one is
# rejected with its reason, at start-up and at run time (ros2 param set).
pt_controller:
  ros__parameters:
    terminal_time_s: 6.0        # prescribed time T, s
    k_plus_theta: 5.0           # scaled PD gain k + theta
    eta: 0.005                  # nonlinear damping gain eta
    alpha: 2.0                  # z = dw/dt + alpha w
    zeta: 0.4                   # gain clipping: mu1 <= 1 / (1 - zeta)
    gain_schedule: clipped      # clipped (46) | unclipped (9) | fixed (mu1 = 1, a PD baseline)
    command_type: joint_state   # joint_state (sensor_msgs/JointState effort) | baxter_core_msgs
    auto_start: true            # t = 0 at the first state once a reference is present
    state_period_s: 0.001       # expected period of /robot/joint_states
    stale_after_periods: 5      # states older than this are not answered
    sample_batch: 10            # answered states per /ptc/reference and diagnostics message
    urdf_path: ""               # estimate model (empty: example-robot-data's Baxter)
    payload_known: false        # the estimate includes the gripper's object while gripping
    payload_mass_kg: 0.0        # its mass, kg (with payload_known)
    realtime_priority: 50       # SCHED_FIFO priority of the loop thread in real time (0: off)
    cpu_affinity: auto          # auto (a core of its own: the second allowed) | none | "2,3"
    robot: /baxter_sim          # whose joint states are taken (a real Baxter: the bridge's node)
    trajectory: /pick_and_place # whose reference and gripper events are taken ("": anyone)
