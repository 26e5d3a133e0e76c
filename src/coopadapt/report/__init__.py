"""Pictures of a run: ``report.png`` (one page of plots) and the animation (a video).

=============== ====================================================================
module          what it holds
=============== ====================================================================
``page``        ``write_report``: the page, its layout, title and claims
``panels``      one function a panel (load path, errors, estimates, V, H, torques)
``figure1``     the paper's Figure 1 for PPP robots (self-motion lines, q*, q(t))
``labels``      the faults in words, torque limits, the claims' verdicts
``outputs``     ``write_run_pictures``: what a results folder gets, in one call
=============== ====================================================================

The animation itself is drawn by :mod:`coopadapt.viz`.
"""

from coopadapt.report.outputs import render_folder, write_run_pictures
from coopadapt.report.page import write_report

__all__ = ["write_report", "write_run_pictures", "render_folder"]
