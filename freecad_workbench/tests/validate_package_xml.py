# Run inside freecadcmd (tests/test_freecad_package.py):
#   freecadcmd -c "exec(compile(open(p).read(), p, 'exec'))"   with FFC_PACKAGE_XML and FFC_RESULT set.
# Reads package.xml with FreeCAD's own App.Metadata and runs the Addon Manager's own developer-mode
# check (CommandAddonManager.validate_package_xml) on it; writes what they found as JSON.
# The check fetches the readme URL; CI has no network, so that one request is answered here with a
# rendered page (everything else is FreeCAD's code as shipped).
import json
import os

import FreeCAD

import Addon
import AddonManager

path = os.environ["FFC_PACKAGE_XML"]
md = FreeCAD.Metadata(path)  # FreeCAD's C++ parser: raises on malformed XML or a bad element


class _Reply:
    def data(self):
        return b"<!DOCTYPE html><html><body>README</body></html>"


class _Network:
    requested = []

    def blocking_get(self, url):
        self.requested.append(url)
        return _Reply()


class _NetworkModule:
    AM_NETWORK_MANAGER = _Network()


class _Console:
    """FreeCAD.Console for the validator: keeps its log lines (its errors go to PrintLog)."""

    lines = []

    def __getattr__(self, name):
        return getattr(FreeCAD.Console, name)

    def PrintLog(self, text):
        self.lines.append(text)


class _FreeCAD:
    Console = _Console()

    def __getattr__(self, name):
        return getattr(FreeCAD, name)


AddonManager.FreeCAD = _FreeCAD()
AddonManager.NetworkManager = _NetworkModule()

addon = Addon.Addon(md.Name, "", Addon.Addon.Status.NOT_INSTALLED, "main")
addon.load_metadata_file(path)
validator = AddonManager.CommandAddonManager.__new__(AddonManager.CommandAddonManager)
validator.validate_package_xml(addon)

addon.extract_metadata_dependencies(addon.metadata)
deps = Addon.Addon.Dependencies()
addon.walk_dependency_tree({}, deps)

workbench = md.Content["workbench"][0]
result = {
    "freecad_version": ".".join(FreeCAD.Version()[:3]),
    "validator_log": _FreeCAD.Console.lines,
    "readme_requested": _Network.requested,
    "name": md.Name,
    "version": md.Version,
    "freecadmin": md.FreeCADMin,
    "first_supported": md.getFirstSupportedFreeCADVersion(),
    "supports_current": bool(md.supportsCurrentFreeCAD()),
    "version_ok": bool(addon.version_is_ok(md)),
    "licenses": md.License,
    "icon": md.Icon,
    "workbench": {"name": workbench.Name, "classname": workbench.Classname, "icon": workbench.Icon,
                  "subdirectory": workbench.Subdirectory, "freecadmin": workbench.FreeCADMin},
    "internal_workbenches": sorted(deps.internal_workbenches),
    "python_required": sorted(deps.python_required),
    "external_addons": [a.name for a in deps.required_external_addons],
}
with open(os.environ["FFC_RESULT"], "w") as fh:
    json.dump(result, fh, indent=2)
