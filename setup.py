"""ament_python package tactile_arm: installs like any ROS 2 Python package."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'tactile_arm'

# One executable per node (the ament layout puts them in lib/tactile_arm). Each entry installs
# the stop request before it imports its node (tactile_arm/node_entry.py).
NODE_EXECUTABLES = ['arm_driver', 'taxel_skin', 'torque_sensors', 'force_estimator',
                    'taclink_camera', 'admittance_controller', 'teleop', 'scene', 'viewer']
# not a node: several of them in one process (`tactile-arm launch <scenario> --compose`)
CONTAINER = 'container'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config', glob('config/*.npz')),
        ('share/' + package_name + '/config', glob('config/*.json')),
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
        'console_scripts': [f'{name} = tactile_arm.node_entry:{name}'
                            for name in NODE_EXECUTABLES + [CONTAINER]]
        + ['tactile-arm = tactile_arm.cli.main:main'],
    },
)
