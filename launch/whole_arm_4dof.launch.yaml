# The whole-sensitive 4-DOF arm (paper 000). `tactile-arm launch whole_arm_4dof`, or on a full
# ROS 2 install `ros2 launch tactile_arm whole_arm_4dof.launch.yaml`.
launch:
- arg: {name: mode, default: realtime}
- node:
    pkg: tactile_arm
    exec: arm_driver
    name: arm_driver
    param:
    - {from: $(find-pkg-share tactile_arm)/config/arm_driver.yaml}
    - {name: scenario, value: whole_arm_4dof}
    - {name: mode, value: $(var mode)}
