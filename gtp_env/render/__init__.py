"""Presentation: frames, the window, publication figures and videos.

- :mod:`~gtp_env.render.frame`: the top-down frame renderer (pygame);
- :mod:`~gtp_env.render.viewer`: what the environment hands to the renderer, and a window;
- :mod:`~gtp_env.render.plots`: publication figures as in the paper's figures 4 and 5;
- :mod:`~gtp_env.render.video`: MP4 / GIF writing and episode recording.

The renderer is imported on first use, so the environment works without pygame.
"""
