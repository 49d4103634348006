# SPDX-License-Identifier: BSD-3-Clause
"""Outputs never damage what they replace: every tool's -o through a symbolic link, a
FIFO, /dev/stdout, `-`, an existing file of mode 0600 and (in a private mount
namespace, as root) a null device; side outputs left byte-identical by a failed run;
two options naming one file; temporaries removed on SIGTERM and after SIGKILL; cost
commands killed with their whole process group."""
import atexit
import os
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from common import BIN, run, SOURCE, TASK, ToolTest  # noqa: E402

FIXTURE = None


def fixture():
    """The paper task's demonstrations, DMPs, a 1-piece and a 3-piece metric, a truth CSV."""
    global FIXTURE
    if FIXTURE is None:
        d = tempfile.mkdtemp(prefix="tsm-outputs-")
        steps = [("simulate-lwr", "demos", TASK, "-o", f"{d}/demos"),
                 ("dmp-fit", f"{d}/demos/dataset.json", "-q", "-o", f"{d}/dmps.json"),
                 ("metric-init", f"{d}/dmps.json", "-q", "-o", f"{d}/m1.json"),
                 ("metric-init", f"{d}/dmps.json", "-q", "--times", "1,2.5,4", "-o", f"{d}/m3.json"),
                 ("simulate-lwr", "truth", TASK, "--query", "6,2.5", "-o", f"{d}/truth.csv")]
        for tool, *args in steps:
            code, _, err = run(tool, *args)
            assert code == 0, err
        atexit.register(shutil.rmtree, d, True)
        FIXTURE = d
    return FIXTURE


def commands(out):
    """One command per tool whose -o is `out`, as argument lists."""
    d = fixture()
    return {
        "simulate-lwr truth": ["simulate-lwr", "truth", TASK, "--query", "6,2.5", "-o", out],
        "simulate-lwr queries": ["simulate-lwr", "queries", TASK, "--count", "3", "-o", out],
        "simulate-lwr run": ["simulate-lwr", "run", TASK, f"{d}/truth.csv", "--query", "6,2.5", "-o", out],
        "dmp-fit": ["dmp-fit", f"{d}/demos/dataset.json", "-q", "-o", out],
        "dmp-rollout": ["dmp-rollout", f"{d}/dmps.json", "--demo", "h3-v1", "-o", out],
        "metric-init": ["metric-init", f"{d}/dmps.json", "-q", "-o", out],
        "metric-refine": ["metric-refine", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--iterations", "3",
                          "--threads", "1", "-q", "-o", out],
        "segment": ["segment", f"{d}/dmps.json", "--metric", f"{d}/m3.json", "--threshold", "0.1", "--no-relearn",
                    "-q", "-o", out],
        "blend": ["blend", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--query", "6,2.5", "-q", "-o", out],
    }


def call(argv, stdout=subprocess.PIPE):
    proc = subprocess.run([os.path.join(BIN, argv[0]), *argv[1:]], stdout=stdout, stderr=subprocess.PIPE,
                          timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def pids_in(path):
    with open(path) as f:
        return [int(p) for p in f.read().split()]


class OutputKinds(ToolTest):
    def expected(self, name):
        """The bytes the command writes to a regular file."""
        ref = self.path(f"ref-{name.replace(' ', '-')}")
        code, _, err = call(commands(ref)[name])
        self.assertEqual(code, 0, err)
        with open(ref, "rb") as f:
            return f.read()

    def test_symbolic_link_stays_and_its_target_is_updated(self):
        os.mkdir(self.path("real"))
        for name in commands("x"):
            with self.subTest(tool=name):
                target = self.path(f"real/{name.replace(' ', '-')}.out")
                link = self.path(f"{name.replace(' ', '-')}.link")
                with open(target, "w") as f:
                    f.write("old\n")
                os.symlink(os.path.relpath(target, self.dir), link)
                code, _, err = call(commands(link)[name])
                self.assertEqual(code, 0, err)
                self.assertTrue(os.path.islink(link), "the link was replaced")
                with open(target, "rb") as f:
                    self.assertEqual(f.read(), self.expected(name))

    def test_dangling_link_creates_its_target(self):
        link = self.path("dangling.json")
        os.symlink("made.json", link)
        code, _, err = call(commands(link)["metric-init"])
        self.assertEqual(code, 0, err)
        self.assertTrue(os.path.islink(link))
        self.assertEqual(self.read("made.json"), self.expected("metric-init"))

    def test_fifo_reader_gets_the_bytes(self):
        for name in commands("x"):
            with self.subTest(tool=name):
                fifo = self.path(f"{name.replace(' ', '-')}.fifo")
                os.mkfifo(fifo)
                got = []
                def read_all(path=fifo):
                    with open(path, "rb") as h:
                        got.append(h.read())
                reader = threading.Thread(target=read_all)
                reader.start()
                code, _, err = call(commands(fifo)[name])
                reader.join(60)
                self.assertEqual(code, 0, err)
                self.assertTrue(stat.S_ISFIFO(os.lstat(fifo).st_mode), "the FIFO was replaced")
                self.assertEqual(got, [self.expected(name)])

    def test_dev_stdout_and_dash(self):
        for name in commands("x"):
            for out in ("/dev/stdout", "-"):
                with self.subTest(tool=name, out=out):
                    code, stdout, err = call(commands(out)[name])
                    self.assertEqual(code, 0, err)
                    self.assertEqual(stdout, self.expected(name))

    def test_dev_stdout_redirected_to_a_file_writes_through_the_descriptor(self):
        with open(self.path("redirected.json"), "wb") as f:
            code, _, err = call(commands("/dev/stdout")["metric-init"], stdout=f)
        self.assertEqual(code, 0, err)
        self.assertEqual(self.read("redirected.json"), self.expected("metric-init"))

    def test_process_substitution(self):
        if not shutil.which("bash"):
            self.skipTest("no bash for >(...)")
        argv = commands("OUT")["metric-init"]
        line = " ".join(os.path.join(BIN, argv[0]) if k == 0 else ("\"$1\"" if a == "OUT" else a)
                        for k, a in enumerate(argv))
        got = self.path("substituted.json")
        proc = subprocess.run(["bash", "-c", f"f() {{ {line}; }}; f >(cat > {got}); wait", "sh"],
                              capture_output=True, timeout=60)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        for _ in range(100):
            if os.path.exists(got) and os.path.getsize(got) > 0:
                break
            time.sleep(0.05)
        self.assertEqual(self.read("substituted.json"), self.expected("metric-init"))

    def test_mode_0600_is_kept(self):
        for name in commands("x"):
            with self.subTest(tool=name):
                out = self.path(f"{name.replace(' ', '-')}.private")
                with open(out, "w") as f:
                    f.write("old\n")
                os.chmod(out, 0o600)
                code, _, err = call(commands(out)[name])
                self.assertEqual(code, 0, err)
                self.assertEqual(stat.S_IMODE(os.stat(out).st_mode), 0o600)
                with open(out, "rb") as f:
                    self.assertEqual(f.read(), self.expected(name))

    def test_a_folder_is_refused(self):
        os.mkdir(self.path("folder"))
        code, _, err = call(commands(self.path("folder"))["metric-init"])
        self.assertEqual(code, 1)
        self.assertIn(b"is a folder", err)

    def test_null_device_in_a_private_mount_namespace(self):
        """As root, /dev is a fresh tmpfs in a mount namespace of the test's own, with a
        null device made by mknod: the real /dev is never touched."""
        if os.geteuid() != 0 or not shutil.which("unshare"):
            self.skipTest("needs root and unshare(1) for a private mount namespace")
        probe = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c",
                                "mount -t tmpfs tmpfs /dev && mknod -m 666 /dev/null c 1 3"],
                               capture_output=True, timeout=30)
        if probe.returncode != 0:
            self.skipTest("cannot mount a tmpfs over /dev in a private mount namespace here: " +
                          probe.stderr.decode(errors="replace").strip())
        for name in commands("x"):
            with self.subTest(tool=name):
                argv = commands("/dev/null")[name]
                line = " ".join(["'" + os.path.join(BIN, argv[0]) + "'"] + ["'" + a + "'" for a in argv[1:]])
                script = ("mount -t tmpfs tmpfs /dev && mknod -m 666 /dev/null c 1 3 && "
                          f"{line} && stat -c %F /dev/null")
                proc = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", script],
                                      capture_output=True, timeout=120)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                self.assertEqual(proc.stdout.decode().strip().splitlines()[-1], "character special file")


class FailedRunsLeaveEveryOutput(ToolTest):
    """A run that fails leaves its main and side outputs byte-identical."""

    def check(self, argv, files):
        before = {}
        for f in files:
            with open(f, "w") as h:
                h.write(f"previous {os.path.basename(f)}\n")
            with open(f, "rb") as h:
                before[f] = h.read()
        code, _, err = call(argv)
        self.assertEqual(code, 1, err)
        for f in files:
            with open(f, "rb") as h:
                self.assertEqual(h.read(), before[f], f)
        self.assertEqual([n for n in os.listdir(self.dir) if ".tmp." in n], [])

    def test_metric_refine_log(self):
        d = fixture()
        log = self.path("curve.csv")
        self.check(["metric-refine", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--iterations", "2", "-q",
                    "--log", log, "-o", self.path("missing-dir/x.json")], [log])

    def test_blend_weights_out(self):
        d = fixture()
        weights = self.path("weights.csv")
        self.check(["blend", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--query", "6,2.5", "-q",
                    "--weights-out", weights, "-o", self.path("missing-dir/x.csv")], [weights])

    def test_blend_output_when_the_side_output_fails(self):
        d = fixture()
        out = self.path("blend.csv")
        self.check(["blend", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--query", "6,2.5", "-q",
                    "--weights-out", self.path("missing-dir/w.csv"), "-o", out], [out])

    def test_simulate_lwr_run_joints(self):
        reach = os.path.join(SOURCE, "data", "tasks", "reach.yaml")
        truth = self.path("reach-truth.csv")
        code, _, err = call(["simulate-lwr", "truth", reach, "--query", "0.5,0,0.2", "-o", truth])
        self.assertEqual(code, 0, err)
        joints = self.path("joints.csv")
        self.check(["simulate-lwr", "run", reach, truth, "--query", "0.5,0,0.2", "--joints", joints, "-o",
                    self.path("missing-dir/report.json")], [joints])


class SameFileTwice(ToolTest):
    def expect_usage(self, argv, text="name the same file"):
        code, _, err = call(argv)
        self.assertEqual(code, 2, err)
        self.assertIn(text.encode(), err)

    def test_blend(self):
        d = fixture()
        base = ["blend", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--query", "6,2.5", "-q"]
        self.expect_usage(base + ["-o", self.path("a.csv"), "--weights-out", self.path("a.csv")])
        self.expect_usage(base + ["-o", "-", "--weights-out", "-"])
        self.expect_usage(base + ["-o", "-", "--weights-out", "/dev/stdout"])
        os.symlink("a.csv", self.path("alias.csv"))
        self.expect_usage(base + ["-o", self.path("a.csv"), "--weights-out", self.path("alias.csv")])

    def test_metric_refine(self):
        d = fixture()
        self.expect_usage(["metric-refine", f"{d}/dmps.json", "--metric", f"{d}/m1.json", "-q",
                           "-o", self.path("m.json"), "--log", self.path("./m.json")])

    def test_simulate_lwr_run(self):
        d = fixture()
        self.expect_usage(["simulate-lwr", "run", TASK, f"{d}/truth.csv", "--query", "6,2.5",
                           "-o", "-", "--joints", "-"])


class Temporaries(ToolTest):
    def test_stale_temporaries_of_a_dead_process_are_removed(self):
        dead = subprocess.Popen(["true"])
        dead.wait()
        stale = self.write(f".out.json.tmp.{dead.pid}.abcdef", "half a file")
        alive = self.write(f".out.json.tmp.{os.getpid()}.ghijkl", "another run's")
        other = self.write(f".other.json.tmp.{dead.pid}.abcdef", "another output's")
        code, _, err = call(commands(self.path("out.json"))["metric-init"])
        self.assertEqual(code, 0, err)
        self.assertFalse(os.path.exists(stale))
        self.assertTrue(os.path.exists(alive), "a live process's temporary was removed")
        self.assertTrue(os.path.exists(other), "another output's temporary was removed")

    def test_sigkill_during_a_large_write_leaves_no_temporary(self):
        # The output is staged unnamed (O_TMPFILE) and named only for its rename: a kill
        # at any moment of the write leaves the old output and nothing beside it. The
        # kills are spread over the run, whose last part is the write of 40 MB.
        d = fixture()
        previous = "previous result\n"
        out = self.write("rollout.csv", previous)
        argv = [os.path.join(BIN, "dmp-rollout"), f"{d}/dmps.json", "--demo", "h3-v1", "--dt", "5e-6", "-o", out]
        started = time.monotonic()
        subprocess.run(argv, check=True, capture_output=True, timeout=300)
        whole = time.monotonic() - started
        self.write("rollout.csv", previous)
        for k in range(12):
            proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(whole * (0.5 + 0.5 * k / 12))
            proc.kill()
            proc.wait()
            left = [n for n in os.listdir(self.dir) if ".tmp." in n]
            self.assertEqual(left, [], f"after a kill at {0.5 + 0.5 * k / 12:.2f} of the run")
            with open(out, "rb") as f:
                head = f.read(len(previous))
            self.assertTrue(head == previous.encode() or head.startswith(b"t,y\n"), head)  # old, or the new whole
            self.write("rollout.csv", previous)

    def refine_with(self, script_text, *extra, timeout=300):
        script = self.write("score.sh", script_text)
        os.chmod(script, 0o755)
        d = fixture()
        env = dict(os.environ, TMPDIR=self.dir)
        argv = [os.path.join(BIN, "metric-refine"), f"{d}/dmps.json", "--metric", f"{d}/m1.json", "--cost-command",
                script, "--query", "6,2.5", "--algorithm", "power", "--iterations", "1", "--rollouts", "2",
                "--threads", "1", "-q", "-o", self.path("refined.json"), *extra]
        return subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE), env

    def alive(self, pid):
        try:
            with open(f"/proc/{pid}/stat") as f:
                return f.read().split(")")[-1].split()[0] != "Z"
        except FileNotFoundError:
            return False

    def test_sigterm_kills_the_cost_command_group_and_removes_its_csv(self):
        pids = self.path("pids")
        proc, _ = self.refine_with(
            "#!/bin/sh\n"
            f"for k in 1 2 3 4 5 6; do sleep 60 & echo $! >> {pids}; done\n"
            f"echo $$ >> {pids}\nsleep 60\necho 1\n")
        for _ in range(200):
            if os.path.exists(pids) and len(pids_in(pids)) >= 7:
                break
            time.sleep(0.05)
        children = pids_in(pids)
        self.assertEqual(len(children), 7)
        self.assertTrue(any(n.startswith("tsm-cost-") for n in os.listdir(self.dir)))
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, -signal.SIGTERM)
        time.sleep(0.2)
        self.assertEqual([p for p in children if self.alive(p)], [], "children outlived metric-refine")
        self.assertEqual([n for n in os.listdir(self.dir) if n.startswith("tsm-cost-")], [])
        self.assertFalse(os.path.exists(self.path("refined.json")))

    def test_a_command_that_exits_but_leaves_a_child_on_stdout_succeeds(self):
        pids = self.path("pids")
        started = time.monotonic()
        proc, _ = self.refine_with(f"#!/bin/sh\nsleep 30 &\necho $! >> {pids}\necho 0.5\n", "--cost-timeout", "5")
        _, err = proc.communicate(timeout=60)
        self.assertEqual(proc.returncode, 0, err)
        self.assertLess(time.monotonic() - started, 20)
        time.sleep(0.2)
        self.assertEqual([p for p in pids_in(pids) if self.alive(p)], [])
        self.assertEqual([n for n in os.listdir(self.dir) if n.startswith("tsm-cost-")], [])

    def test_timeout_kills_the_group(self):
        pids = self.path("pids")
        proc, _ = self.refine_with(f"#!/bin/sh\nsleep 30 &\necho $! >> {pids}\nsleep 30\necho 1\n",
                                   "--cost-timeout", "0.5")
        _, err = proc.communicate(timeout=60)
        self.assertEqual(proc.returncode, 1)
        self.assertIn(b"timed out after 0.5 s", err)
        time.sleep(0.2)
        self.assertEqual([p for p in pids_in(pids) if self.alive(p)], [])
        self.assertEqual([n for n in os.listdir(self.dir) if n.startswith("tsm-cost-")], [])

    def test_a_timeout_of_1e300_is_no_timeout(self):
        proc, _ = self.refine_with("#!/bin/sh\necho 0.25\n", "--cost-timeout", "1e300")
        _, err = proc.communicate(timeout=60)
        self.assertEqual(proc.returncode, 0, err)


if __name__ == "__main__":
    unittest.main(verbosity=2)
