"""recorder_node on a disk that refuses to write, end to end.

The recorder runs under a file-size limit (RLIMIT_FSIZE, with SIGXFSZ ignored so that write() fails with
EFBIG, as a full disk fails with ENOSPC): a small relay process (ours, in the recorder's process group)
sets the limit for its child only, so the log the test reads is not limited. (Fast DDS's shared-memory
segments are files too: below ~0.5 MB it falls back to UDP, so the limit stays above that.)

* full while recording: one error line naming the bag file and the OS error, no traceback, exit 1, no
  metadata.yaml; ``gnc bag-repair`` recovers exactly the messages the line says are on disk, in order;
* unwritable at start-up (no room for the header, or a folder that cannot be created): exit 2 and one
  line naming output_dir, nothing left behind.
"""
from __future__ import annotations

import re
import textwrap
import time

import pytest

from spacecraft_gnc import bag as B
from spacecraft_gnc.ros import names

from test_recorder import QUIET_ENV, Publishers, _recorder_args, _wait_log

pytestmark = pytest.mark.ros

STATE = names.absolute(names.STATE)

#: argv: limit (bytes), then the command. Relays the child's output; SIGINT/SIGTERM are the child's (the
#: whole process group receives them); exits with the child's code.
RELAY = textwrap.dedent("""
    import resource, signal, subprocess, sys
    limit = int(sys.argv[1])

    def limited():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_DFL)
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    child = subprocess.Popen(sys.argv[2:], preexec_fn=limited, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    for line in child.stdout:
        sys.stdout.buffer.write(line)
        sys.stdout.buffer.flush()
    code = child.wait()
    sys.exit(code if code >= 0 else 128 - code)
""")


def _start_limited(node_processes, limit: int, ros_args: list[str]):
    from spacecraft_gnc.ros.processes import executable
    return node_processes.start("python", "-c", RELAY, str(limit), executable("recorder_node"),
                                name="recorder_node", ros_args=ros_args, env=QUIET_ENV)


def test_disk_full_while_recording_one_line_exit_1_and_repair(ros_context, node_processes, tmp_path):
    import spacecraft_gnc_msgs.msg as msgs
    from spacecraft_gnc.cli import main as gnc

    limit = 640 * 1024          # above Fast DDS's shared-memory segment (~0.5 MB; below it SHM falls back to UDP)
    bag = tmp_path / "run" / "bag"
    proc = _start_limited(node_processes, limit, _recorder_args(bag, [STATE], flush_period=0.1, log_period=0.0))
    _wait_log(proc, r"ready: 1 of 1 topics subscribed at start-up")
    pub = Publishers(ros_context)
    sent = 0
    try:
        states = pub.add(STATE, msgs.GyrostatState)
        pub.wait_matched([STATE])
        deadline = time.monotonic() + 60
        while proc.alive() and time.monotonic() < deadline:      # ~0.4 MB/s until the limit
            for _ in range(100):
                states.publish(msgs.GyrostatState(step=sent, run_id="disk-full"))
                sent += 1
            time.sleep(0.05)
        code = proc.popen.wait(15)
        t_dead = time.time()                                    # within a publishing round (~0.05 s) of exit
    finally:
        pub.close()
    log = proc.log_text()
    assert code == 1, log
    errors = [line for line in log.splitlines() if "[ERROR]" in line]
    assert len(errors) == 1 and "Traceback" not in log, log
    found = re.search(r"cannot write (\S+): \[Errno 27\] File too large; recording stopped after (\d+) "
                      r"messages, (\d+) on disk: `gnc bag-repair (\S+)` recovers them", errors[0])
    assert found, errors[0]
    assert found.group(1) == str(bag / "bag.mcap") and found.group(4) == str(bag)
    written, on_disk = int(found.group(2)), int(found.group(3))
    t_error = float(re.search(r"\[ERROR\] \[(\d+\.\d+)\]", errors[0]).group(1))
    print(f"\nRLIMIT_FSIZE {limit} B: {sent} published, {written} written, {on_disk} flushed when the write "
          f"failed; exit {code} within {t_dead - t_error:.2f} s of the error line:\n{errors[0]}")
    assert not (bag / "metadata.yaml").exists()
    assert (bag / "bag.mcap").stat().st_size <= limit
    assert gnc(["bag-repair", str(bag)]) == 0
    report = B.repair_bag(bag)
    assert not report["repaired"] and report["recovered"] == on_disk > 0, (report, on_disk)
    steps = [m.step for _, m in B.read_run(bag)[STATE]]
    assert steps == list(range(on_disk))           # the flushed prefix, in order (nothing lost before it)
    assert B.verify_bag(bag)["agree"]


@pytest.mark.parametrize("case", ["no room for the header", "folder cannot be created"])
def test_unwritable_output_dir_at_start_up_exits_2(node_processes, tmp_path, case):
    if case == "no room for the header":
        bag = tmp_path / "bag"
        proc = _start_limited(node_processes, 16, _recorder_args(bag, [STATE]))
        message = rf"parameter output_dir: '{re.escape(str(bag))}': cannot write the bag: \[Errno 27\] File too large"
    else:
        bag = tmp_path / "proc" / "bag"
        (tmp_path / "proc").symlink_to("/proc/self/fdinfo")          # mkdir there fails even for root
        proc = node_processes.start("recorder_node", ros_args=_recorder_args(bag, [STATE]), env=QUIET_ENV)
        message = rf"parameter output_dir: '{re.escape(str(bag))}': cannot create the bag: \[Errno \d+\] "
    assert proc.popen.wait(30) == 2, proc.log_text()
    # (under a 16-byte limit Fast DDS's shared-memory transport cannot start either: its own lines, RTPS_*)
    lines = [line for line in proc.log_text().splitlines() if line.strip() and "RTPS_" not in line]
    assert len(lines) == 1 and re.match(rf"recorder_node: {message}", lines[0]), lines
    assert not bag.exists() or not any(bag.iterdir())
