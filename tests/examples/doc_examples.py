#!/usr/bin/env python3
"""Runs every gst-launch-1.0 line of the README and doc/*.md (doc/elements.md
holds the elements' doc comments, what gst-inspect-1.0 shows), so that an
example that stops working fails here.

Each line runs as written, in a directory that holds the files the examples
read (cloth.mwv, cloth.pc2 and cloth.obj, cow.pc2 and cow.obj, walk.mdd, OBJ
sequences), with these substitutions only, so that it ends by itself:
  - a display sink (autovideosink, autoaudiosink) is fakesink num-buffers=25;
  - a meshtestsrc without num-buffers gets num-buffers=100;
  - an RTP receiver (udpsrc port=P) runs with the sender of its file that
    sends to P, or else the first sender of its file sent to P; ports are
    moved to a range of this process's own.
doc/rtp.md is left to tests/rtp/examples.sh, which runs its lines (rtpbin,
RTSP) as examples/rtp-send.sh, rtp-receive.sh and rtsp-view.sh.

usage: doc_examples.py SOURCE_DIR BUILD_DIR DATA_DIR
(GST_REGISTRY comes from the environment.)
"""
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

TIMEOUT = 120
SKIP_FILES = {"rtp.md"}


def example_lines(path):
    """The gst-launch-1.0 lines of path's code blocks, continuations joined."""
    out = []
    in_block = False
    lines = open(path, encoding="utf-8").read().split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.lstrip().startswith("```"):
            in_block = not in_block
        elif in_block and line.lstrip().startswith("gst-launch-1.0 "):
            cmd = line.strip()
            while cmd.endswith("\\") and i + 1 < len(lines):
                i += 1
                cmd = cmd[:-1].rstrip() + " " + lines[i].strip()
            out.append(cmd)
        i += 1
    return out


def bounded(cmd):
    """cmd with the substitutions that make it end by itself."""
    cmd = re.sub(r"\bauto(video|audio)sink\b", "fakesink num-buffers=25", cmd)
    parts = re.split(r"(\s!\s)", cmd)
    for k, part in enumerate(parts):
        if re.match(r"^(gst-launch-1.0(\s+-\w+)*\s+)?meshtestsrc\b", part.strip()) \
                and "num-buffers=" not in part:
            parts[k] = part.replace("meshtestsrc", "meshtestsrc num-buffers=100", 1)
    return "".join(parts)


def port_of(cmd, element):
    m = re.search(element + r"\b[^!]*?\bport=(\d+)", cmd)
    return int(m.group(1)) if m else None


def with_port(cmd, element, port):
    return re.sub("(" + element + r"\b[^!]*?\bport=)\d+", r"\g<1>%d" % port, cmd)


def make_inputs(work, build, data):
    """The files the examples read."""
    env_cli = os.path.join(build, "tools", "meshwave")
    steps = [
        "gst-launch-1.0 -q meshtestsrc pattern=cloth num-buffers=100 ! "
        "meshcacheenc topology-location=cloth.obj ! filesink location=cloth.pc2",
        "gst-launch-1.0 -q filesrc location=cloth.pc2 ! meshcacheparse "
        "topology-location=cloth.obj ! meshwaveenc segment=25 ! "
        "filesink location=cloth.mwv",
        "gst-launch-1.0 -q filesrc location=cow.pc2 ! meshcacheparse "
        "topology-location=cow.obj ! meshcacheenc format=mdd ! "
        "filesink location=walk.mdd",
    ]
    shutil.copy(os.path.join(data, "cow.pc2"), work)
    shutil.copy(os.path.join(data, "cow.obj"), work)
    for step in steps:
        subprocess.run(step, shell=True, cwd=work, check=True, timeout=TIMEOUT)
    for seq in ("objs", "frames"):
        os.makedirs(os.path.join(work, seq))
        subprocess.run([env_cli, "convert", "cloth.pc2", "--topology",
                        "cloth.obj", "-o", os.path.join(seq, "%04d.obj")],
                       cwd=work, check=True, timeout=TIMEOUT,
                       stdout=subprocess.DEVNULL)


def run(cmds, work, log):
    """Runs cmds at once (the first one first); TRUE if all exit 0."""
    procs = []
    with open(log, "w") as f:
        for k, cmd in enumerate(cmds):
            procs.append(subprocess.Popen(["timeout", str(TIMEOUT)] + shlex.split(cmd),
                                          cwd=work, stdout=f, stderr=f))
            if k == 0 and len(cmds) > 1:
                time.sleep(1)   # the receiver listens before the sender starts
        return all(p.wait() == 0 for p in procs)


def main():
    src, build, data = sys.argv[1:4]
    work = tempfile.mkdtemp(prefix="doc-examples-")
    os.environ["GST_PLUGIN_PATH"] = os.path.join(build, "plugin")
    make_inputs(work, build, data)
    base_port = 30000 + (os.getpid() % 2000) * 8
    failed = 0
    ran = 0
    paths = sorted(glob.glob(os.path.join(src, "doc", "*.md"))) + [os.path.join(src, "README.md")]
    for path in paths:
        if os.path.basename(path) in SKIP_FILES:
            continue
        lines = [bounded(c) for c in example_lines(path)]
        senders = [c for c in lines if "udpsink" in c]
        for n, cmd in enumerate(lines):
            if "udpsink" in cmd:
                continue        # run with its receiver
            cmds = [cmd]
            if "udpsrc" in cmd:
                port = port_of(cmd, "udpsrc")
                match = [s for s in senders if port_of(s, "udpsink") == port]
                if not match and not senders:
                    print("FAIL: %s: no sender for %s" % (os.path.basename(path), cmd))
                    failed += 1
                    continue
                sender = (match or senders)[0]
                new = base_port + (n % 8)
                cmds = [with_port(cmd, "udpsrc", new), with_port(sender, "udpsink", new)]
            ran += 1
            log = os.path.join(work, "line-%d.log" % ran)
            if run(cmds, work, log):
                print("ok: %s: %s" % (os.path.basename(path), cmds[0]))
            else:
                failed += 1
                print("FAIL: %s: %s" % (os.path.basename(path), " & ".join(cmds)))
                with open(log) as f:
                    for line in f.read().splitlines()[-15:]:
                        print("    " + line)
    print("%d example lines run, %d failed" % (ran, failed))
    if failed == 0:
        shutil.rmtree(work)
    return 1 if failed or ran == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
