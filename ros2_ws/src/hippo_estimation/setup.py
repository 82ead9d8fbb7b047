from setuptools import find_packages, setup

package_name = "hippo_estimation"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hippo developers",
    maintainer_email="hippo@example.org",
    description="The navigation estimator node: IMU, depth and delayed pose fixes fused into odometry",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "estimator = hippo_estimation.estimator_node:main",
    ]},
)
