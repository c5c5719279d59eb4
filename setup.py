"""Only what pyproject.toml cannot say: install ``cuelearn-gymnasium.pth``
into site-packages (see ``cuelearn._gymnasium_plugin``) as a data file whose
target is site-packages relative to the installation prefix."""

import os
import sysconfig

from setuptools import setup

site_packages = os.path.relpath(sysconfig.get_path("purelib"), sysconfig.get_path("data"))
setup(data_files=[(site_packages, ["src/cuelearn-gymnasium.pth"])])
