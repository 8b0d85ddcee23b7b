"""What the server refuses: files outside the page, hostile messages, requests without the
token on a public address, and a crowd of clients at once."""

import base64
import os
import socket
import threading
import urllib.error
import urllib.request

from conftest import REPO, wait_final

HEAD = REPO / "examples" / "head.toml"


def get(server, path, headers=None):
    """Status and body of a GET sent byte for byte as given (no client-side normalization)."""
    lines = [f"GET {path} HTTP/1.1", f"Host: 127.0.0.1:{server.port}", "Connection: close"]
    lines += [f"{k}: {v}" for k, v in (headers or {}).items()]
    answer = server.raw(("\r\n".join(lines) + "\r\n\r\n").encode())
    head, _, body = answer.partition(b"\r\n\r\n")
    return int(head.split(b" ")[1]), body


def test_no_path_reaches_a_file(serve):
    server = serve(HEAD)
    scene = "/" + str(HEAD.relative_to(REPO))
    for path in [
        "/../../etc/passwd",
        "/%2e%2e/%2e%2e/etc/passwd",
        "/%2E%2E%2F%2E%2E%2Fetc%2Fpasswd",
        "/assets/../../etc/passwd",
        "/assets/..%2F..%2Fetc%2Fpasswd",
        "/assets/%2e%2e%5c%2e%2e%5cetc%5cpasswd",
        "/assets/%252e%252e%252fetc%252fpasswd",
        "//etc/passwd",
        "/etc/passwd",
        "/assets//etc/passwd",
        "/assets/app.js/../../../etc/passwd",
        scene,
        "/assets/" + HEAD.name,
        "/examples/data/",
    ]:
        status, body = get(server, path)
        assert status in (400, 404), f"{path}: {status}"
        assert b"root:" not in body and b"[camera]" not in body, path
    status, body = get(server, "/assets/app.js")
    assert status == 200 and b"WebSocket" in body
    assert server.alive()


def open_socket(page, server, messages):
    """Opens a WebSocket from the page, sends `messages` after the hello and returns how it
    closed and the errors it was sent."""
    return page.evaluate(
        """([url, messages]) => new Promise((resolve) => {
             const ws = new WebSocket(url);
             const errors = [];
             ws.onmessage = (e) => {
               if (typeof e.data !== 'string') return;
               const m = JSON.parse(e.data);
               if (m.type === 'hello') for (const t of messages) ws.send(t);
               if (m.type === 'error') errors.push(m.message);
             };
             ws.onclose = (e) => resolve({code: e.code, reason: e.reason, errors});
             setTimeout(() => resolve({code: 'open', errors}), 8000);
           })""",
        [f"ws://127.0.0.1:{server.port}/ws", messages],
    )


def view(**fields):
    import json

    v = {"type": "view", "seq": 1, "width": 64, "height": 48,
         "camera": {"eye": [0, 0, 3], "lookat": [0, 0, 0], "up": [0, 1, 0], "fov": 30}}
    v.update(fields)
    return json.dumps(v)


def test_hostile_messages_close_only_their_connection(serve, context):
    server = serve(HEAD)
    page = context.new_page()
    page.goto(server.url)
    wait_final(page)
    for message, expect in [
        (view(width=100000, height=100000), "width, height"),
        (view(file="/etc/passwd"), "unknown field"),
        (view(volume={"step": 1e-9}), "volume.step"),
        ('{"type": "read", "path": "/etc/passwd"}', "unknown variant"),
        ("not json", "malformed"),
        ('{"type": "preset", "name": "../../etc/passwd"}', None),
    ]:
        result = open_socket(page, server, [message])
        if expect is None:
            # A preset that names no shipped table is an error the page hears; no file is read
            # and the connection stays.
            assert result["code"] == "open" and "not one of volray's presets" in result["errors"][0]
            continue
        assert result["code"] == 1008, (message, result)
        assert expect in result["reason"], (message, result)
        assert server.alive()
    # The page opened first still renders.
    seq = page.evaluate("window.volray.seq")
    page.select_option("#mode", "mip")
    wait_final(page, seq)
    assert page.evaluate("window.volray.connected")


def test_a_public_address_requires_the_token(serve, context):
    server = serve(HEAD, "--host", "0.0.0.0")
    assert server.token and len(server.token) == 32
    # A token one character off: its last hex digit changed (never to itself).
    wrong = server.token[:-1] + ("1" if server.token[-1] == "0" else "0")
    for path in ["/", "/assets/app.js", "/status", f"/?token={wrong}"]:
        status, _ = get(server, path)
        assert status == 403, path
    ws_headers = {"Upgrade": "websocket", "Connection": "Upgrade", "Sec-WebSocket-Version": "13",
                  "Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode()}
    status, _ = get(server, "/ws", ws_headers)
    assert status == 403
    status, _ = get(server, f"/?token={server.token}")
    assert status == 200
    # The page works through the token in its address (and the cookie it sets).
    page = context.new_page()
    page.goto(f"http://127.0.0.1:{server.port}/?token={server.token}")
    wait_final(page)


def test_fifty_clients_at_once_are_served_or_refused_cleanly(serve, context):
    server = serve(HEAD)
    answers = [None] * 50
    sockets = []
    lock = threading.Lock()

    def connect(i):
        try:
            s = socket.create_connection(("127.0.0.1", server.port), timeout=10)
            key = base64.b64encode(os.urandom(16)).decode()
            s.sendall((f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\nUpgrade: websocket\r\n"
                       f"Connection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: {key}\r\n\r\n").encode())
            answers[i] = int(s.recv(4096).split(b" ")[1])
            with lock:
                sockets.append(s)
        except OSError as e:
            answers[i] = repr(e)

    threads = [threading.Thread(target=connect, args=(i,)) for i in range(50)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(a in (101, 503) for a in answers), answers
    assert answers.count(101) == 16 and answers.count(503) == 34, answers
    assert server.alive()
    for s in sockets:
        s.close()
    # Once they are gone, a page is served as before.
    page = context.new_page()
    page.goto(server.url)
    wait_final(page)
    assert server.status()["pages"] == 1
