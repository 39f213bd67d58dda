"""tilted_tip_30: press the button with the fingertips, the gripper tilted 30 degrees from down.

A second pose between the built-in styles, this one nearer tip_vertical's: tip_vertical takes any
fingertip press within 20 degrees of vertical (and scores a 30-degree one a full 10), this style
asks for 30 +- 10 degrees, so its near misses (15 and 45 degrees) sit on either side of the
tip_vertical boundary and of the fingertip-contact one at ~45 degrees. The intent and the
satisfied test are tilted_tip_60's (`TiltedTip`, formula in that file's docstring) at a target
of 30 degrees.

`TiltedTip` is loaded from its file beside this one by the plugin loader, as the CLI loads any
`file.py:Class`: plugin files are not a package, so `import tilted_tip_60` would not find it.
"""

from __future__ import annotations

from pathlib import Path

from custom_behaviors.registry import load

TiltedTip = load("teachers", f"{Path(__file__).with_name('tilted_tip_60.py')}:TiltedTip")


class TiltedTip30(TiltedTip):  # type: ignore[misc, valid-type]  # a class loaded at run time
    """Fingertip pads on the cap, gripper tilted 30 degrees from vertical."""

    name = "tilted_tip_30"
    description = "press the button with the fingertips, gripper tilted 30 degrees from down"
    target_tilt_deg = 30.0
