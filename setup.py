"""ament_python package tactile_arm: installs like any ROS 2 Python package."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'tactile_arm'

# One executable per node (the ament layout puts them in lib/tactile_arm).
NODE_EXECUTABLES = {
    'arm_driver': 'tactile_arm.nodes.arm_driver:main',
    'taxel_skin': 'tactile_arm.nodes.taxel_skin:main',
    'torque_sensors': 'tactile_arm.nodes.torque_sensors:main',
    'force_estimator': 'tactile_arm.nodes.force_estimator:main',
    'taclink_camera': 'tactile_arm.nodes.taclink_camera:main',
    'admittance_controller': 'tactile_arm.nodes.admittance_controller:main',
    'teleop': 'tactile_arm.nodes.teleop:main',
}
# not a node: several of them in one process (`tactile-arm launch <scenario> --compose`)
CONTAINER = 'container = tactile_arm.nodes.container:main'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config', glob('config/*.npz')),
        ('share/' + package_name + '/config/teleop_profiles',
         glob('config/teleop_profiles/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.yaml')),
        ('share/' + package_name + '/models', glob('models/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='tactile_arm developers',
    maintainer_email='tactile-arm@example.org',
    description='Simulated whole-body tactile robot arm with a touch safety loop.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [f'{name} = {target}' for name, target in NODE_EXECUTABLES.items()]
        + [CONTAINER, 'tactile-arm = tactile_arm.cli.main:main'],
    },
)
