"""What the rendering tests need: offscreen OpenGL (EGL or OSMesa), which .ci/run installs."""

from extras import unavailable


def require_offscreen_opengl() -> None:
    """A skip where there is no offscreen OpenGL; a failure in CI, which must run these tests."""
    from agonist.app.reports import video

    try:
        video.gl_context(16, 16).free()
    except RuntimeError as error:
        unavailable(f"no offscreen OpenGL here: {error}")
