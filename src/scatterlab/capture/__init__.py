"""From photographs to a comparable scene (paper II §3): HDR merging (:mod:`~scatterlab.capture.hdr`), camera colour
calibration against a ColorChecker (:mod:`~scatterlab.capture.calibration`), mirror-probe environment maps (:mod:`~scatterlab.capture.probe`)
and marker placement (:mod:`~scatterlab.capture.placement`). numpy, scipy and colour-science; no Mitsuba."""
