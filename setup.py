# Installed by catkin_python_setup(); do not run directly.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["composite_nav", "composite_nav.sim", "composite_nav.tools", "composite_nav.nav"],
                                 package_dir={"": "src"}))
