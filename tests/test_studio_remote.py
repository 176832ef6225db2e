"""The studio's scripted client (agonist.app.studio.remote) against a real viser server: it learns the
page's GUI elements by their labels, sets values and presses buttons as a browser would, and follows
the server's own changes."""

import socket
import threading
import time

import pytest

from extras import needed


def free_port() -> int:
    """A TCP port free on the loopback address (the OS's pick for a socket bound to port 0)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def until(condition, timeout: float = 5.0) -> bool:
    """Polls ``condition`` every 10 ms until it holds or ``timeout`` [s] passes; whether it held."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.01)
    return bool(condition())


@pytest.fixture
def page():
    """A viser server on a free loopback port with a number, a button that records its clicks and
    a dropdown; stopped at the end."""
    viser = needed("viser")
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    clicks = threading.Event()
    number = server.gui.add_number("K0 [N/m]", initial_value=5000.0)
    button = server.gui.add_button("push")
    button.on_click(lambda _event: clicks.set())
    dropdown = server.gui.add_dropdown("mode", options=("hold", "track"), initial_value="hold")
    try:
        yield server, number, clicks, dropdown
    finally:
        server.stop()


def test_the_client_drives_and_follows_the_page(page):
    from agonist.app.studio.remote import StudioClient

    server, number, clicks, dropdown = page
    with StudioClient(f"http://127.0.0.1:{server.get_port()}", timeout=5.0) as client:
        # the page's elements arrive in the replay, several messages to a frame, before the constructor returns
        assert {"K0 [N/m]", "push", "mode"} <= set(client.labels())
        assert client.messages_received() >= 1
        assert client.value("K0 [N/m]") == 5000.0
        assert client.value("mode") == "hold"

        client.set("K0 [N/m]", 800.0)
        assert until(lambda: number.value == 800.0)
        assert client.value("K0 [N/m]") == 800.0
        client.set("mode", "track")
        assert until(lambda: dropdown.value == "track")

        client.press("push")
        assert clicks.wait(5.0)
        with pytest.raises(TypeError, match="not a button"):
            client.press("mode")

        number.value = 3.0  # a change on the server's side reaches the client
        assert until(lambda: client.value("K0 [N/m]") == 3.0)

        server.gui.add_checkbox("late", initial_value=True)
        client.wait_for("late", timeout=5.0)
        assert client.value("late") is True
        with pytest.raises(TimeoutError, match="never"):
            client.wait_for("never", timeout=0.1)

        with pytest.raises(KeyError, match=r"no GUI element labelled 'stiffness'.*K0 \[N/m\]"):
            client.value("stiffness")
        with pytest.raises(KeyError, match="stiffness"):
            client.set("stiffness", 1.0)


def test_a_failed_connection_names_the_url():
    needed("viser")
    from agonist.app.studio.remote import StudioClient

    url = f"ws://127.0.0.1:{free_port()}"  # nothing listens there
    with pytest.raises(ConnectionError, match=url):
        StudioClient(url, timeout=2.0)
