"""The ucav's surfaces as test data: read from its manifest, as the library does (the tests
name them only as data about this one aircraft)."""

from ucav_jsb.aircraft import aircraft_root, read_manifest

UCAV_DIR = aircraft_root() / "ucav"
UCAV_MANIFEST = read_manifest(UCAV_DIR)
SURFACES: tuple[str, ...] = UCAV_MANIFEST.surfaces


def yawless_ucav(folder):
    """A copy of the ucav in ``folder`` (a pathlib.Path) without its surfaces' yawing moments,
    so nothing moves yaw; returns the copy's folder."""
    import re
    import shutil

    craft = folder / "ucav"
    shutil.copytree(UCAV_DIR, craft)
    xml = craft / "ucav.xml"
    text, n = re.subn(r'<function name="aero/coefficient/Cn_(aileron_left|aileron_right|'
                      r'rudder)">.*?</function>', "", xml.read_text(), flags=re.S)
    assert n == 3
    xml.write_text(text)
    return craft
