"""The planner's help text (one click away: the panel's "Help" button) and the page's small additions.

``page_extras_html`` is an HTML snippet put once in the panel.  It adds what
viser itself does not offer, in the page only (nothing here reaches the
solver): the Ctrl+Z / Ctrl+Shift+Z (and Ctrl+Y) keys, which click the panel's
own Undo / Redo buttons when no text field has the focus; a grab cursor over a
fingertip (viser shows a pointer over any draggable node: the fingertips are
the only ones); and it hides viser's own green "File uploaded successfully"
toast, which appears for every finished transfer, also for a file the planner
then refuses -- the planner reports the outcome itself.
"""

from __future__ import annotations

import html

HELP_MARKDOWN = """
**What the planner does.** For a part pushed or tumbled over the floor by
robot fingers (no grasp), it chooses for every finger whether it is
*position*-controlled or *force*-controlled, so that the manipulation stays
stable (Maeda & Arai, *Planning of graspless manipulation by multiple robot
fingers*).

**Stability z.** The best combination maximises z, the margin by which the
part resists a disturbance in every direction: z > 0 is stable, z <= 0 is
not. "unbounded" means no disturbance direction can move it.

**Colours.** Blue fingertip: position-controlled; orange: force-controlled
(the thick arrow is its commanded force f_com, the grey bar behind it f_max);
red: no stable combination. Green cones: static floor contacts (friction
cones); magenta arrow: a sliding contact's cone edge; grey dot: a contact that
separates. Black arrows: nominal contact forces; violet: the desired motion;
brown: gravity at the centre of mass (black dot).

**Frames.** The small red/green/blue axes are the *object frame*: finger
points, motion and tumble edges are typed in that frame. The labelled x, y, z
arrows on the floor in front of the object are the *world* frame; the grid's cell size is
written next to them.

**Dragging.** Press on a fingertip sphere (the cursor becomes a hand) and
move: the finger slides over the surface, staying on its own face and
crossing an edge where the pointer leaves the face; the point under the
pointer is shown next to it and the plan is re-solved as you drag. Drag
elsewhere to turn the view; Files -> Reset view frames the object again.

**Typing numbers.** A value is applied once you stop typing (about 0.6 s),
so intermediate values such as the 1 of 12 are not solved, and the planner
never writes into a field you typed in during the last 2 s.

**Undo / Redo.** The buttons at the top, or Ctrl+Z and Ctrl+Shift+Z (Ctrl+Y)
when no text field has the focus, step through every edit, drag and load.
Choosing another preset asks first when it would discard edits.

**Messages.** Errors stay until you close them; every message is also kept
in the Messages folder. The panel collapses by clicking its title bar.
"""

_KEYS_JS = """
if (!window.__grasplessKeys) {
  window.__grasplessKeys = true;
  document.addEventListener('keydown', function (e) {
    if (!(e.ctrlKey || e.metaKey)) return;
    var k = e.key.toLowerCase();
    if (k !== 'z' && k !== 'y') return;
    var t = document.activeElement;
    if (t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.isContentEditable)) return;
    var want = (k === 'y' || e.shiftKey) ? 'Redo' : 'Undo';
    var b = Array.from(document.querySelectorAll('button')).find(function (x) {
      return x.textContent.trim() === want;
    });
    if (b) { e.preventDefault(); b.click(); }
  }, true);
}
"""

_STYLE = """
canvas[style*="cursor: pointer"] { cursor: grab !important; }
canvas[style*="cursor: pointer"]:active { cursor: grabbing !important; }
.mantine-Notification-root:has(.tabler-icon-check) { display: none !important; }
"""


def page_extras_html() -> str:
    """Return a ``<style>`` and a one-off script (run by an image's ``onerror``: innerHTML runs no ``<script>``)."""
    return (
        f"<style>{_STYLE}</style>"
        f'<img alt="" src="data:,x" style="display:none" data-testid="page-extras" '
        f'onerror="{html.escape(" ".join(_KEYS_JS.split()), quote=True)}">'
    )


__all__ = ["HELP_MARKDOWN", "page_extras_html"]
