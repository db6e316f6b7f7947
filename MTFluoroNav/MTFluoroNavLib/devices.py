"""OpenIGTLink device names (Plus conventions): transforms are <From>To<To>
("NeedleToTracker"), the fluoro image Image_Reference; frame names never contain "To"."""
import re

IMAGE_REFERENCE = "Image_Reference"
_TRANSFORM = re.compile(r"^([A-Z][A-Za-z0-9]*?)To([A-Z][A-Za-z0-9]*)$")


def split_transform_name(name):
    """("Needle", "Tracker") for "NeedleToTracker"; None when the name is not a transform's."""
    m = _TRANSFORM.match(name or "")
    if not m or "To" in m.group(1) or "To" in m.group(2):
        return None
    return m.group(1), m.group(2)


def transform_name(frm, to):
    for part in (frm, to):
        if not part or "To" in part:
            raise ValueError("frame names must be non-empty and must not contain 'To' (got %r)" % part)
    return "%sTo%s" % (frm, to)


def tools_to_tracker(device_names, tracker="Tracker"):
    """The tools streamed relative to the tracker, {tool: device name}, e.g. {"Needle": "NeedleToTracker"}."""
    tools = {}
    for name in device_names:
        parts = split_transform_name(name)
        if parts and parts[1] == tracker:
            tools[parts[0]] = name
    return tools


def reuse_or_create(existing_names, wanted_names):
    """Which wanted nodes already exist (reused, as OpenIGTLinkIF names incoming nodes by
    device name) and which must be created: (reuse, create), each sorted."""
    existing = set(existing_names)
    wanted = list(dict.fromkeys(wanted_names))
    return sorted(n for n in wanted if n in existing), sorted(n for n in wanted if n not in existing)
