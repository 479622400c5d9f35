"""The installed package's version, in one place: the package, provenance and sweep manifests read it.

May import: the standard library only.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("acr_des")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"
