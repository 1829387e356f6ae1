# UR5e with the TacLink (paper 001). `tactile-arm launch ur5e_taclink [link:=stiff]`, or on a
# full ROS 2 install `ros2 launch tactile_arm ur5e_taclink.launch.yaml`.
launch:
- arg: {name: link, default: soft}
- arg: {name: mode, default: realtime}
- node:
    pkg: tactile_arm
    exec: arm_driver
    name: arm_driver
    param:
    - {from: $(find-pkg-share tactile_arm)/config/arm_driver.yaml}
    - {name: scenario, value: ur5e_taclink}
    - {name: link, value: $(var link)}
    - {name: mode, value: $(var mode)}
