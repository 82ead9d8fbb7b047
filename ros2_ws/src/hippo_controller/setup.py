from setuptools import find_packages, setup

package_name = "hippo_controller"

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
    description="HippoCampus control laws, reference trajectories; controller and reference nodes",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "controller = hippo_controller.controller_node:main",
        "reference = hippo_controller.reference_node:main",
        "param = hippo_controller.param_tool:main",
    ]},
)
