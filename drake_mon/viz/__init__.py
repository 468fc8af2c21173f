"""The presentation stage: everything drawn from a mission log, never inside a system.

The paper's figures (:mod:`~drake_mon.viz.figures`), a monitoring run's
(:mod:`~drake_mon.viz.monitoring_figures`), the axes both share (:mod:`~drake_mon.viz.axes`),
the animation (:mod:`~drake_mon.viz.animate`) and its replay and scene, the colours and the
picture of the block diagram.
"""
