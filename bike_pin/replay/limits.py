"""The numbers of the replay's options: frame rates, key frames, playback speeds, the live viewer's wait.

Standard library only: the command line's parser states them in ``bike-pin view``'s flags without
importing NumPy or meshcat.  :mod:`~bike_pin.replay.frames` and :mod:`~bike_pin.replay.live` check
against them.
"""

#: Frame-rate bounds of the replay [1/s].
MIN_FPS = 30
MAX_FPS = 240
#: Most key frames one replay may have (duration / speed * fps): bounds the HTML file
#: (about 0.3 kB a frame, so < 100 MB) and the live stream before either is produced.
#: The longest run (1000 s) at real speed and MAX_FPS fits.
MAX_FRAMES = 240_000
#: Valid playback speed factors and explicit frame rates [-, 1/s].
SPEED_RANGE = (1e-3, 1e3)
FPS_RANGE = (1.0, 1000.0)
#: Valid wait for a browser [s] (exclusive lower bound): up to a day.
TIMEOUT_RANGE = (0.0, 86400.0)

__all__ = ["FPS_RANGE", "MAX_FPS", "MAX_FRAMES", "MIN_FPS", "SPEED_RANGE", "TIMEOUT_RANGE"]
