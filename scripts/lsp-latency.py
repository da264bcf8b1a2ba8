#!/usr/bin/env python3
"""Times `spinal lsp` as an editor sees it: for each file, open it, then make EDITS edits (a
comment appended to the last line, full-document sync as the server asks for), and time each
from the `didChange` written to the `publishDiagnostics` read back. Prints the median and the
worst per file, in ms.

    python3 scripts/lsp-latency.py [--spinal target/release/spinal] [--edits 30] FILE...
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import time


def send(p, msg):
    body = json.dumps(msg).encode()
    p.stdin.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
    p.stdin.flush()


def read(p):
    length = None
    while True:
        line = p.stdout.readline()
        if not line:
            raise RuntimeError("spinal lsp closed its output")
        line = line.strip()
        if not line:
            break
        k, _, v = line.partition(b":")
        if k.lower() == b"content-length":
            length = int(v)
    return json.loads(p.stdout.read(length))


def until_diagnostics(p, uri):
    while True:
        m = read(p)
        if m.get("method") == "textDocument/publishDiagnostics" and m["params"]["uri"] == uri:
            return m["params"]["diagnostics"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spinal", default="target/release/spinal")
    ap.add_argument("--edits", type=int, default=30)
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    p = subprocess.Popen([a.spinal, "lsp"], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    send(p, {"jsonrpc": "2.0", "id": 1, "method": "initialize",
             "params": {"processId": None, "rootUri": None, "capabilities": {}}})
    read(p)
    send(p, {"jsonrpc": "2.0", "method": "initialized", "params": {}})
    print(f"{'file':45} {'lines':>6} {'open':>8} {'edit median':>12} {'edit worst':>11}  diagnostics")
    for f in a.files:
        path = pathlib.Path(f).resolve()
        uri = path.as_uri()
        text = path.read_text()
        t0 = time.perf_counter()
        send(p, {"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {
            "textDocument": {"uri": uri, "languageId": "spinal", "version": 1, "text": text}}})
        diags = until_diagnostics(p, uri)
        opened = (time.perf_counter() - t0) * 1e3
        times = []
        for k in range(a.edits):
            edited = text + f"// edit {k}\n"
            t0 = time.perf_counter()
            send(p, {"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {
                "textDocument": {"uri": uri, "version": k + 2},
                "contentChanges": [{"text": edited}]}})
            diags = until_diagnostics(p, uri)
            times.append((time.perf_counter() - t0) * 1e3)
        print(f"{f:45} {text.count(chr(10)):6} {opened:8.1f} {statistics.median(times):12.1f}"
              f" {max(times):11.1f}  {len(diags)}")
    send(p, {"jsonrpc": "2.0", "id": 2, "method": "shutdown", "params": None})
    read(p)
    send(p, {"jsonrpc": "2.0", "method": "exit", "params": None})
    p.wait(timeout=10)


if __name__ == "__main__":
    main()
