# Paper 001's collision controller on the whole-sensitive 4-DOF arm (paper 000) with the taxel +
# torque force vector: the graph run of `tactile-arm experiment whole-arm-collision`
# (docs/experiments.md, "Whole-arm compliance"). `tactile-arm launch whole_arm_collision
# teleop:=true`, or on a full ROS 2 install `ros2 launch tactile_arm whole_arm_collision.launch.yaml`.
# arm_driver (whole_arm_4dof_obstacle: the padded post at the upper arm) -> /sim/skin/<patch>/contacts
#   -> taxel_skin -> /skin/<patch>/taxels --+
# arm_driver -> /joint_states -> torque_sensors -> /joint_torques --+-> force_estimator (taxel)
# force_estimator -> /contact/wrench + /contact/point -> admittance_controller (whole-arm params:
# M, C on all four joints, contact_body auto) -> /joint_velocity_controller/commands -> arm_driver
# teleop (teleop:=true, scripted, 4 joints) -> /teleop/joint_velocity -> admittance_controller
# start_positions: the driver's start pose ('' = the model's, where the post touches the skin;
# the batch starts 0.02 rad of J1 before the touch, e.g. start_positions:=1.5508,0,0,0).
launch:
- arg: {name: mode, default: realtime}
- arg: {name: use_sim_time, default: 'false'}   # true: sim time + /clock (slowed, lockstep)
- arg: {name: thread_priority, default: '50'}   # SCHED_FIFO of the sensing-to-command chain (docs/architecture.md); 0: normal
- arg: {name: strategy, default: reactive}
- arg: {name: start_positions, default: ''}
- arg: {name: teleop, default: 'false'}
- arg: {name: scene, default: 'false'}     # scene: /scene/markers + /robot_description (RViz, Foxglove)
- arg: {name: viewer, default: 'false'}    # viewer: the arm live in a web browser (docs/viewer.md)
- arg: {name: viewer_port, default: '8080'}   # its page: http://127.0.0.1:<port> (0: a free port)
- arg: {name: profile, default: whole_arm_upper_arm_0p2.yaml}
- node:
    pkg: tactile_arm
    exec: arm_driver
    name: arm_driver
    param:
    - {from: $(find-pkg-share tactile_arm)/config/arm_driver.yaml}
    - {name: scenario, value: whole_arm_4dof_obstacle}
    - {name: mode, value: $(var mode)}
    - {name: publish_clock, value: $(var use_sim_time)}
    - {name: start_positions, value: '$(var start_positions)'}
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
    - {name: sources, value: taxel}
    - {name: model, value: whole_arm_4dof_obstacle}
    - {name: joints, value: 'shoulder_pitch,shoulder_roll,upper_arm_yaw,elbow'}
    - {name: taxel_patches, value: 'upper_arm,forearm'}
- node:
    pkg: tactile_arm
    exec: admittance_controller
    name: admittance_controller
    param:
    - {from: $(find-pkg-share tactile_arm)/config/admittance_controller_whole_arm.yaml}
    - {name: thread_priority, value: $(var thread_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
    - {name: strategy, value: $(var strategy)}
- node:
    pkg: tactile_arm
    exec: teleop
    name: teleop
    if: $(var teleop)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/teleop.yaml}
    - {name: use_sim_time, value: $(var use_sim_time)}
    - {name: n_joints, value: 4}
    - {name: profile_file, value: $(var profile)}
- node:
    pkg: tactile_arm
    exec: scene
    name: scene
    if: $(var scene)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/scene.yaml}
    - {name: scenario, value: whole_arm_4dof_obstacle}
- node:
    pkg: tactile_arm
    exec: viewer
    name: viewer
    if: $(var viewer)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/viewer.yaml}
    - {name: scenario, value: whole_arm_4dof_obstacle}
    - {name: port, value: $(var viewer_port)}
