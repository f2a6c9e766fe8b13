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
import re

HELP_MARKDOWN = """
**What the planner does.** For a part pushed or tumbled over the floor by
robot fingers (no grasp), it chooses for every finger whether it is
*position*-controlled or *force*-controlled, so that the manipulation stays
stable (Maeda & Arai, *Automatic Determination of Finger Control Modes for
Graspless Manipulation*).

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

**Reading the plan** (folder below the combinations): the certified bracket
on the true stability, each force finger's band of commands, the limiting
disturbance (red arrow at the centre of mass), the contacts a combination with
internal force squeezes (yellow), and the **Objective**: max stability, or the
least total finger force keeping z >= Z.

**Sweep** (tab): solves a family of scenarios along one motion or parameter
(a tilt, a finger sliding over its face, a friction or load ramp) and plots z
of every combination and the mode schedule with the fewest switches; the
slider shows one sample in the scene. **Simulate** executes the plan in
MuJoCo; **Task** plans a whole manipulation to a goal pose.

**Map** (folder): paints over the faces where one finger keeps the plan
stable (colour: its z) and, with **Place**, searches finger placements to
preview (cyan ghosts) and apply.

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
  var isNumberBox = function (t) {
    return !!(t && t.tagName === 'INPUT' && t.closest && t.closest('.mantine-NumberInput-root'));
  };
  var labelOf = function (t) {
    for (var e = t; e && e !== document.body; e = e.parentElement) {
      var l = e.querySelector && e.querySelector('label');
      if (l) return l.textContent.trim();
    }
    return 'This field';
  };
  var say = function (text) {
    var n = document.getElementById('graspless-typed-note');
    if (!n) {
      n = document.createElement('div');
      n.id = 'graspless-typed-note';
      n.setAttribute('data-testid', 'typed-note');
      n.setAttribute('role', 'alert');
      n.style.cssText = 'position:fixed;left:50%;bottom:1em;transform:translateX(-50%);z-index:1000;'
        + 'background:#c92a2a;color:#fff;padding:0.4em 0.8em;border-radius:4px;font:13px sans-serif;';
      document.body.appendChild(n);
    }
    n.textContent = text;
    n.style.display = 'block';
    clearTimeout(window.__grasplessNoteTimer);
    window.__grasplessNoteTimer = setTimeout(function () { n.style.display = 'none'; }, 8000);
  };
  var plain = function (x) {
    return x.toLocaleString('en-US', {useGrouping: false, maximumFractionDigits: 20});
  };
  document.addEventListener('keydown', function (e) {
    var t = document.activeElement;
    if (!(e.ctrlKey || e.metaKey)) {
      if (isNumberBox(t) && (t.dataset.typed || /^[eE]$/.test(e.key))) {
        /* an exponent (1e9): the box takes digits only, so the number is written out as it is typed */
        var typed = t.dataset.typed || t.value;
        if (/^[-+0-9eE]$/.test(e.key)) typed += e.key;
        else if (e.key === 'Backspace') typed = typed.slice(0, -1);
        else if (e.key.length === 1 || e.key === 'Delete') typed = '';
        else return;
        if (!/[eE]/.test(typed)) { t.dataset.typed = ''; return; }
        e.preventDefault();
        t.dataset.typed = typed;
        var x = Number(typed);
        if (/[eE][-+]?[0-9]+$/.test(typed) && isFinite(x)) {
          t.select();
          document.execCommand('insertText', false, plain(x));
          say(labelOf(t) + ': ' + typed + ' = ' + plain(x));
        } else say(labelOf(t) + ': ' + typed + '\u2026');
        return;
      }
      if (isNumberBox(t) && /^[-0-9.]$/.test(e.key) && !e.altKey) {
        /* "-", "-0", "-0." are the number -0, which the box shows as "0": the minus would be lost as it
           is typed.  It is kept aside (and said so) until the number is not zero, then written in front. */
        var next = t.value.slice(0, t.selectionStart) + e.key + t.value.slice(t.selectionEnd);
        if (t.dataset.minus === '1' && e.key !== '-') next = '-' + next;
        var zero = /^-0*[.]?0*$/.test(next);
        if (next.charAt(0) === '-' && (zero || t.dataset.minus === '1')) {
          e.preventDefault();
          t.dataset.minus = zero ? '1' : '';
          t.select();
          document.execCommand('insertText', false, zero ? next.slice(1) || '' : next);
          if (zero) say(labelOf(t) + ': minus kept; it shows once a digit other than 0 is typed');
          return;
        }
      } else if (isNumberBox(t) && e.key === 'Backspace' && t.value === '') {
        t.dataset.minus = '';
      }
      if (isNumberBox(t) && e.key.length === 1 && !/[0-9.\\-]/.test(e.key)) {
        e.preventDefault();
        say(labelOf(t) + ': ' + JSON.stringify(e.key) + ' is not part of a number');
      }
      return;
    }
    var k = e.key.toLowerCase();
    if (k !== 'z' && k !== 'y') return;
    if (t && !isNumberBox(t) && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.isContentEditable)) return;
    var want = (k === 'y' || e.shiftKey) ? 'Redo' : 'Undo';
    var b = Array.from(document.querySelectorAll('button')).find(function (x) {
      return x.textContent.trim() === want;
    });
    e.preventDefault();
    if (b) b.click();
  }, true);
  document.addEventListener('focusout', function (e) {
    if (e.target && e.target.dataset) { e.target.dataset.typed = ''; e.target.dataset.minus = ''; }
  }, true);
  document.addEventListener('paste', function (e) {
    var t = e.target;
    if (!isNumberBox(t)) return;
    var text = (e.clipboardData ? e.clipboardData.getData('text') : '').trim();
    if (/^[-+]?([0-9]+[.]?[0-9]*|[.][0-9]+)$/.test(text)) return;
    e.preventDefault();
    var x = Number(text);
    if (text !== '' && isFinite(x)) { document.execCommand('insertText', false, plain(x)); return; }
    say(labelOf(t) + ': ' + JSON.stringify(text.slice(0, 40)) + ' is not a number');
  }, true);
}
"""


_STYLE = """
canvas[style*="cursor: pointer"] { cursor: grab !important; }
canvas[style*="cursor: pointer"]:active { cursor: grabbing !important; }
.mantine-Notification-root:has(.tabler-icon-check) { display: none !important; }
"""


def row_style(uuids: tuple[str, ...]) -> str:
    """Return CSS that puts the panel's buttons of ``uuids`` (consecutive, each in its own block) on one row."""
    if not uuids or not all(re.fullmatch(r"[A-Za-z0-9_-]+", u) for u in uuids):
        return ""  # ids as viser makes them only: a style's text is not escaped
    boxes = ", ".join(f'div:has(> [id="{u}"])' for u in uuids)
    return (
        f"{boxes} {{ display: inline-block; vertical-align: top; box-sizing: border-box; "
        "margin-inline: 0 !important; "
        f"width: calc((100% - 2 * var(--mantine-spacing-xs)) / {len(uuids)}); padding-inline: 0.2em; }}"
        f'div:has(> [id="{uuids[0]}"]) {{ margin-left: var(--mantine-spacing-xs) !important; }}'
    )


def page_extras_html(row: tuple[str, ...] = ()) -> str:
    """Return a ``<style>`` and a one-off script (run by an image's ``onerror``: innerHTML runs no ``<script>``).

    ``row``: the ids of buttons shown side by side (viser gives each button a row of its own).
    """
    return (
        f"<style>{_STYLE}{row_style(row)}</style>"
        f'<img alt="" src="data:,x" style="display:none" data-testid="page-extras" '
        f'onerror="{html.escape(" ".join(_KEYS_JS.split()), quote=True)}">'
    )


__all__ = ["HELP_MARKDOWN", "page_extras_html"]
