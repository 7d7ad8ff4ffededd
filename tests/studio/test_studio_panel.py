"""The studio's panel without a browser: tabs, help, the per-user display switch, the IK chain
shown. Real servers and real websocket clients speaking viser's protocol."""

from __future__ import annotations

import os
import sys

import pytest

pytest.importorskip("viser")
sys.path.insert(0, os.path.dirname(__file__))

from test_studio_browser import family_state  # noqa: E402
from test_studio_security import Client, client_session  # noqa: E402

from manikin.studio.app import Studio  # noqa: E402
from manikin.studio.panels import MODE_HELP, MODES  # noqa: E402


@pytest.fixture(scope="module")
def studio():
    s = Studio(family_state(), port=0, autosave_interval=60).start()
    yield s
    s.stop()


@pytest.fixture()
def sessions(studio):
    clients = [Client(studio.port, studio.auth_headers()) for _ in range(2)]
    made = [client_session(studio, c)[0] for c in clients]
    yield made
    for c in clients:
        c.close()


def _inside(handle, container) -> bool:
    """Whether a GUI handle sits (at any depth) in ``container`` (a tab or folder)."""
    gui = handle._impl.gui_api
    cid = handle._impl.parent_container_id
    while cid not in ("root", container._id if hasattr(container, "_id") else
                      container._impl.uuid):
        parent = gui._container_handle_from_uuid.get(cid)
        if parent is None or not hasattr(parent, "_impl"):
            return False
        cid = parent._impl.parent_container_id
    return cid != "root"


def test_the_panel_is_tabs_with_a_help_tab(sessions):
    s, _ = sessions
    assert list(s.tab) == ["Pose", "Animate", "Figures", "Files", "View", "Help"]
    for handle, tab in ((s.mode_dd, "Pose"), (s.ik_method_dd, "Pose"),
                        (s.time_slider, "Animate"), (s.frame_slider, "Animate"),
                        (s.library_dd, "Figures"), (s.claim_btn, "Figures"),
                        (s.export_btn, "Files"), (s.display_dd, "View"),
                        (s.units_dd, "View"), (s.help_md, "Help")):
        assert _inside(handle, s.tab[tab]), (handle.label if hasattr(handle, "label") else
                                             handle, tab)
    assert not _inside(s.mode_dd, s.tab["Help"]) and not _inside(s.figure_dd, s.tab["Pose"])
    text = s.help_md.content
    for mode in MODES:
        assert f"**{mode}**: {MODE_HELP[mode]}" in text
    for keys in ("Ctrl+Z", "Ctrl+Shift+Z", "| R |", "| G |", "| F |", "| Home |", "| M |",
                 "| K |"):
        assert keys in text, keys
    assert "orbit the camera" in text
    # the IK settings are shown in IK drag mode only
    assert not s.ik_folder.visible
    s.set_mode("IK drag")
    assert s.ik_folder.visible
    s.set_mode("rings")
    assert not s.ik_folder.visible
