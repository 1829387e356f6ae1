# The whole-sensitive 4-DOF arm (paper 000). `tactile-arm launch whole_arm_4dof`, or on a full
# ROS 2 install `ros2 launch tactile_arm whole_arm_4dof.launch.yaml`.
# arm_driver -> /sim/skin/<patch>/contacts -> taxel_skin -> /skin/<patch>/taxels ---+
# arm_driver -> /joint_states -> torque_sensors -> /joint_torques ------------------+-> force_estimator
# force_estimator -> /contact/point, /contact/wrench, /contact/regions (world frame)
launch:
- arg: {name: mode, default: realtime}
- arg: {name: use_sim_time, default: 'false'}   # true: sim time + /clock (slowed, lockstep)
- arg: {name: thread_priority, default: '0'}   # no controller, no loop to protect: the normal scheduler (50: SCHED_FIFO)
- arg: {name: viewer, default: 'false'}    # viewer: the arm live in a web browser (docs/viewer.md)
- arg: {name: viewer_port, default: '8080'}   # its page: http://127.0.0.1:<port> (0: a free port)
- node:
    pkg: tactile_arm
    exec: arm_driver
    name: arm_driver
    param:
    - {from: $(find-pkg-share tactile_arm)/config/arm_driver.yaml}
    - {name: scenario, value: whole_arm_4dof}
    - {name: mode, value: $(var mode)}
    - {name: publish_clock, value: $(var use_sim_time)}
- node:
    pkg: tactile_arm
    exec: taxel_skin
    name: taxel_skin
    param:
    - {from: $(find-pkg-share tactile_arm)/config/taxel_skin.yaml}
    - {name: thread_priority, value: $(var thread_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: tactile_arm
    exec: torque_sensors
    name: torque_sensors
    param:
    - {from: $(find-pkg-share tactile_arm)/config/torque_sensors.yaml}
    - {name: thread_priority, value: $(var thread_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: tactile_arm
    exec: force_estimator
    name: force_estimator
    param:
    - {from: $(find-pkg-share tactile_arm)/config/force_estimator.yaml}
    - {name: thread_priority, value: $(var thread_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: tactile_arm
    exec: viewer
    name: viewer
    if: $(var viewer)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/viewer.yaml}
    - {name: scenario, value: whole_arm_4dof}
    - {name: port, value: $(var viewer_port)}
