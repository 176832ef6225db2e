"""A scripted client of a viser page (viser 1.1.1): it speaks the page's websocket protocol as a
browser does, so that the studio's tests and bench can drive its GUI without a browser.

The protocol, as viser's server speaks it (``viser.infra._infra``):

* the websocket's subprotocol is ``viser-v<version>``; the server closes a connection whose version
  differs from its own;
* a frame from the server is 8 bytes (little-endian) of the decompressed size, 8 bytes of the
  compressed size, that many bytes of zstd-compressed msgpack ``{"messages": [...], "timestampSec",
  "binaryBufferLengths"}``, then the binary buffers, each at an 8-byte-aligned offset of the frame,
  that the messages' placeholders ``{"__binary_index": i, "dtype": ...}`` stand for;
* a frame from the client is the plain msgpack of one message, a dict with its ``"type"``;
* a GUI element is announced by a ``Gui<Kind>Message`` with its ``uuid``, its ``props`` (among them
  its ``label``) and, for an input, its ``value``; a ``GuiUpdateMessage`` (``uuid``, ``updates``)
  changes its value or props, in either direction; a ``GuiRemoveMessage`` removes it;
* the server counts a client as connected (and runs GUI callbacks for it) once the client has
  reported its camera (a ``ViewerCameraMessage``), and marks the end of its replay of the page's
  state with a ``ReplayDoneMessage``.
"""

from __future__ import annotations

import dataclasses
import threading
from typing import Any, Optional

import msgspec.msgpack
import numpy as np
import viser
import websockets.exceptions
import zstandard
from websockets.sync.client import connect
from websockets.typing import Subprotocol

#: The message type of a button (a press is a ``GuiUpdateMessage`` with the value True).
BUTTON = "GuiButtonMessage"

#: The camera the client reports when it connects, as a browser reports its own (the server counts
#: a client as connected only after its first camera message): a pose (wxyz quaternion, position
#: [m]) looking at the origin, a vertical field of view [rad], clip planes [m], an image [px].
CAMERA: dict[str, Any] = {
    "wxyz": (1.0, 0.0, 0.0, 0.0),
    "position": (0.0, 0.0, 3.0),
    "fov": 1.3,
    "near": 0.01,
    "far": 1000.0,
    "image_height": 720,
    "image_width": 1280,
    "look_at": (0.0, 0.0, 0.0),
    "up_direction": (0.0, 0.0, 1.0),
}


def websocket_url(url: str) -> str:
    """``url`` as a websocket address: ``http://`` becomes ``ws://``, ``https://`` becomes ``wss://``,
    and an address with no scheme (``127.0.0.1:8080``) gets ``ws://``."""
    for scheme, replacement in (("http://", "ws://"), ("https://", "wss://")):
        if url.startswith(scheme):
            return replacement + url[len(scheme) :]
    if url.startswith(("ws://", "wss://")):
        return url
    return "ws://" + url


def decode_frame(frame: bytes) -> list[dict[str, Any]]:
    """The messages (dicts, each with its ``"type"``) of one frame from a viser server, in the order
    the server sent them; a binary placeholder becomes a 1-D NumPy array (read-only, a view of the
    frame) of its dtype. Raises ValueError on a frame shorter than its header says."""
    if len(frame) < 16:
        raise ValueError(f"a viser frame has a 16-byte header; this one has {len(frame)} bytes")
    size = int.from_bytes(frame[0:8], "little")
    compressed = int.from_bytes(frame[8:16], "little")
    end = 16 + compressed
    if end > len(frame):
        raise ValueError(f"a viser frame of {len(frame)} bytes says it holds {compressed} compressed bytes")
    inner = zstandard.ZstdDecompressor().decompress(frame[16:end], max_output_size=size)
    payload = msgspec.msgpack.decode(inner)
    buffers: list[memoryview] = []
    view = memoryview(frame)
    offset = end
    for length in payload.get("binaryBufferLengths", ()):
        offset += -offset % 8
        if offset + length > len(frame):
            raise ValueError(f"a viser frame of {len(frame)} bytes is short of its binary buffers")
        buffers.append(view[offset : offset + length])
        offset += length
    messages = payload.get("messages", ())
    if buffers:
        return [_resolved(message, buffers) for message in messages]
    return list(messages)


def _resolved(value: Any, buffers: list[memoryview]) -> Any:
    """``value`` with its binary placeholders replaced by arrays of ``buffers``."""
    if isinstance(value, dict):
        if "__binary_index" in value and "dtype" in value:
            return np.frombuffer(buffers[value["__binary_index"]], dtype=np.dtype(value["dtype"]))
        return {key: _resolved(item, buffers) for key, item in value.items()}
    if isinstance(value, list):
        return [_resolved(item, buffers) for item in value]
    return value


def _plain(value: Any) -> Any:
    """A value as the server's handle holds it: msgpack's arrays (lists) as tuples."""
    if isinstance(value, list):
        return tuple(_plain(item) for item in value)
    return value


@dataclasses.dataclass
class _Element:
    """A GUI element as the server announced it: its message type, props and value."""

    kind: str
    props: dict[str, Any]
    value: Any

    @property
    def label(self) -> Optional[str]:
        label = self.props.get("label")
        return label if isinstance(label, str) else None


class StudioClient:
    """A scripted client of a viser page (the studio's tests and bench use it): it connects over the
    page's websocket, learns the GUI elements by their labels, sets values and presses buttons as a
    browser would.

    ``url`` is the page's address (``ws://127.0.0.1:8080``, ``http://...`` or ``host:port``);
    ``timeout`` [s] bounds the connection, the wait for the server's replay of the page (the
    constructor returns once the elements that already exist are known) and, by default,
    :meth:`wait_for`. A background thread keeps reading the server's frames, so the values known
    here follow the server's changes; the connection ends at :meth:`close` or at the end of a
    ``with`` block. Elements the page adds for each client as it connects (``client.gui``) may come
    after the constructor returns: :meth:`wait_for` waits for one.

    Where two elements share a label, the label names the one announced last. As in a browser, a
    value set here is not echoed back by the server: :meth:`value` returns it at once."""

    def __init__(self, url: str, timeout: float = 10.0):
        self.url = websocket_url(url)
        self.timeout = timeout
        self._condition = threading.Condition()
        self._elements: dict[str, _Element] = {}  # by uuid, in the order announced
        self._frames = 0
        self._replayed = False
        self._ended: Optional[str] = None  # why the connection ended, once it has
        self._send_lock = threading.Lock()
        try:
            self._socket = connect(
                self.url,
                subprotocols=[Subprotocol(f"viser-v{viser.__version__}")],
                compression=None,
                max_size=None,
                open_timeout=timeout,
                close_timeout=timeout,
            )
        except (OSError, websockets.exceptions.WebSocketException) as error:
            raise ConnectionError(f"could not connect to the viser page at {self.url}: {error}") from error
        self._reader = threading.Thread(target=self._read, name=f"StudioClient {self.url}", daemon=True)
        self._reader.start()
        try:
            self._send({"type": "ViewerCameraMessage", **CAMERA})
        except ConnectionError:
            pass  # the server closed at once: the reason is awaited below
        with self._condition:
            self._condition.wait_for(lambda: self._replayed or self._ended is not None, timeout)
            replayed, ended = self._replayed, self._ended
        if not replayed:
            self.close()
            reason = ended or f"its state did not arrive within {timeout} s"
            raise ConnectionError(f"the viser page at {self.url}: {reason}")

    def __enter__(self) -> StudioClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def labels(self) -> list[str]:
        """The labels of the GUI elements announced so far (and not removed), in the order announced,
        each once."""
        with self._condition:
            labels = [element.label for element in self._elements.values()]
        return list(dict.fromkeys(label for label in labels if label is not None))

    def value(self, label: str) -> Any:
        """The value of the element ``label`` as the server last sent it (its updates applied) or as
        :meth:`set` last set it; None for an element without one (a folder). Vectors are tuples."""
        with self._condition:
            return self._element(label)[1].value

    def props(self, label: str) -> dict[str, Any]:
        """A copy of the props of the element ``label`` (``label``, ``disabled``, ``visible``, ``min``,
        ``options``, ..., as the server last sent them)."""
        with self._condition:
            return dict(self._element(label)[1].props)

    def set(self, label: str, value: Any) -> None:
        """Sets the element ``label`` to ``value`` as a browser would: a ``GuiUpdateMessage`` to the
        server (which runs the element's on_update callbacks). A NumPy value is sent as its list or
        scalar. Raises ConnectionError once the connection has ended."""
        if hasattr(value, "tolist"):
            value = value.tolist()
        with self._condition:
            uuid, element = self._element(label)
            element.value = _plain(value)
        self._send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})

    def press(self, label: str) -> None:
        """Clicks the button ``label`` (its on_click callbacks run on the server). Raises TypeError if
        the element is not a button, ConnectionError once the connection has ended."""
        with self._condition:
            uuid, element = self._element(label)
        if element.kind != BUTTON:
            raise TypeError(f"the GUI element {label!r} is a {element.kind}, not a button ({BUTTON})")
        self._send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": True}})

    def wait_for(self, label: str, timeout: Optional[float] = None) -> None:
        """Waits until an element labelled ``label`` has been announced, at most ``timeout`` [s] (by
        default the client's). Raises TimeoutError if none has been by then, ConnectionError if the
        connection ends first."""
        limit = self.timeout if timeout is None else timeout
        with self._condition:
            self._condition.wait_for(lambda: self._find(label) is not None or self._ended is not None, limit)
            if self._find(label) is not None:
                return
            known = self._known()
            if self._ended is not None:
                raise ConnectionError(f"the viser page at {self.url} ended ({self._ended}) before {label!r} appeared")
        raise TimeoutError(f"no GUI element labelled {label!r} within {limit} s; known: {known}")

    def messages_received(self) -> int:
        """The frames (websocket messages, each of one or more viser messages) received so far."""
        with self._condition:
            return self._frames

    def close(self) -> None:
        """Closes the connection and waits for the reading thread to end. Closing twice is harmless."""
        self._socket.close()
        if self._reader is not threading.current_thread():
            self._reader.join(self.timeout)

    def _element(self, label: str) -> tuple[str, _Element]:
        """The uuid and element of ``label`` (the caller holds the condition); KeyError if none."""
        found = self._find(label)
        if found is None:
            raise KeyError(f"no GUI element labelled {label!r}; known: {self._known()}")
        return found

    def _find(self, label: str) -> Optional[tuple[str, _Element]]:
        for uuid, element in reversed(list(self._elements.items())):
            if element.label == label:
                return uuid, element
        return None

    def _known(self) -> list[str]:
        return list(dict.fromkeys(e.label for e in self._elements.values() if e.label is not None))

    def _send(self, message: dict[str, Any]) -> None:
        """Sends one message to the server (a msgpack frame)."""
        frame = msgspec.msgpack.encode(message)
        try:
            with self._send_lock:
                self._socket.send(frame)
        except websockets.exceptions.ConnectionClosed as error:
            raise ConnectionError(f"the viser page at {self.url} closed the connection: {error}") from error

    def _read(self) -> None:
        """The reading thread: decodes the server's frames and applies their messages until the
        connection ends."""
        reason = "the connection closed"
        try:
            for frame in self._socket:
                if isinstance(frame, str):
                    continue
                messages = decode_frame(frame)
                with self._condition:
                    self._frames += 1
                    for message in messages:
                        self._apply(message)
                    self._condition.notify_all()
        except websockets.exceptions.ConnectionClosed as error:
            reason = f"the connection closed: {error}"
        except Exception as error:  # a frame that does not decode: the connection cannot be trusted
            reason = f"a frame did not decode ({type(error).__name__}: {error})"
            self._socket.close()
        finally:
            with self._condition:
                self._ended = reason
                self._condition.notify_all()

    def _apply(self, message: dict[str, Any]) -> None:
        """Applies one server message to the known elements (the caller holds the condition)."""
        kind = message.get("type")
        uuid = message.get("uuid")
        if kind == "ReplayDoneMessage":
            self._replayed = True
        elif kind == "GuiUpdateMessage":
            element = self._elements.get(uuid) if isinstance(uuid, str) else None
            if element is not None:
                for key, item in message.get("updates", {}).items():
                    if key == "value":
                        element.value = _plain(item)
                    else:
                        element.props[key] = item
        elif kind == "GuiRemoveMessage":
            if isinstance(uuid, str):
                self._elements.pop(uuid, None)
        elif kind == "ResetGuiMessage":
            self._elements.clear()
        elif isinstance(kind, str) and kind.startswith("Gui") and isinstance(uuid, str):
            props = message.get("props")
            if isinstance(props, dict) and "label" in props:
                self._elements.pop(uuid, None)  # announced again: it moves to the end
                self._elements[uuid] = _Element(kind, dict(props), _plain(message.get("value")))
