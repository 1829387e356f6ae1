# UR5e with the TacLink (paper 001). `tactile-arm launch ur5e_taclink [link:=stiff]`, or on a
# full ROS 2 install `ros2 launch tactile_arm ur5e_taclink.launch.yaml`.
# arm_driver -> /joint_states -> admittance_controller -> /joint_velocity_controller/commands
# teleop (teleop:=true, scripted) -> /teleop/joint_velocity -> admittance_controller
# /sim/taclink/nodes -> taclink_camera -> /taclink/cam{0,1}/image_raw -> force_estimator
# (sources taclink) -> /contact/wrench + /contact/point -> admittance_controller; the stiff link:
# link:=stiff contact_source:=observer sensing:=false; with the ground truth instead of the
# estimate: contact_wrench:=/ground_truth/contact_wrench contact_point:=/ground_truth/contact_point
launch:
- arg: {name: link, default: soft}
- arg: {name: mode, default: realtime}
- arg: {name: use_sim_time, default: 'false'}   # true: sim time + /clock (slowed, lockstep)
- arg: {name: thread_priority, default: '50'}   # SCHED_FIFO of the sensing-to-command chain (docs/architecture.md); 0: normal
- arg: {name: strategy, default: reactive}
- arg: {name: contact_source, default: estimate}
- arg: {name: contact_wrench, default: /contact/wrench}
- arg: {name: contact_point, default: /contact/point}
- arg: {name: teleop, default: 'false'}
- arg: {name: profile, default: toward_fixture_0p2.yaml}
- arg: {name: sensing, default: 'true'}    # taclink_camera + force_estimator (soft link)
- arg: {name: scene, default: 'false'}     # scene: /scene/markers + /robot_description (RViz, Foxglove)
- arg: {name: viewer, default: 'false'}    # viewer: the arm live in a web browser (docs/viewer.md)
- arg: {name: viewer_port, default: '8080'}   # its page: http://127.0.0.1:<port> (0: a free port)
- node:
    pkg: tactile_arm
    exec: arm_driver
    name: arm_driver
    param:
    - {from: $(find-pkg-share tactile_arm)/config/arm_driver.yaml}
    - {name: scenario, value: ur5e_taclink}
    - {name: link, value: $(var link)}
    - {name: mode, value: $(var mode)}
    - {name: publish_clock, value: $(var use_sim_time)}
- node:
    pkg: tactile_arm
    exec: taclink_camera
    name: taclink_camera
    if: $(var sensing)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/taclink_camera.yaml}
    - {name: thread_priority, value: $(var thread_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: tactile_arm
    exec: force_estimator
    name: force_estimator
    if: $(var sensing)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/force_estimator.yaml}
    - {name: thread_priority, value: $(var thread_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
    - {name: sources, value: taclink}
    - {name: model, value: ur5e_taclink}
    - {name: joints, value: 'shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint'}
- node:
    pkg: tactile_arm
    exec: admittance_controller
    name: admittance_controller
    param:
    - {from: $(find-pkg-share tactile_arm)/config/admittance_controller.yaml}
    - {name: thread_priority, value: $(var thread_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
    - {name: link, value: $(var link)}
    - {name: strategy, value: $(var strategy)}
    - {name: contact_source, value: $(var contact_source)}
    ros_args: -r /contact/wrench:=$(var contact_wrench) -r /contact/point:=$(var contact_point)
- node:
    pkg: tactile_arm
    exec: teleop
    name: teleop
    if: $(var teleop)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/teleop.yaml}
    - {name: use_sim_time, value: $(var use_sim_time)}
    - {name: profile_file, value: $(var profile)}
    ros_args: -r /contact/wrench:=$(var contact_wrench)
- node:
    pkg: tactile_arm
    exec: scene
    name: scene
    if: $(var scene)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/scene.yaml}
    - {name: link, value: $(var link)}
- node:
    pkg: tactile_arm
    exec: viewer
    name: viewer
    if: $(var viewer)
    param:
    - {from: $(find-pkg-share tactile_arm)/config/viewer.yaml}
    - {name: link, value: $(var link)}
    - {name: port, value: $(var viewer_port)}
