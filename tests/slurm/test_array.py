# SPDX-License-Identifier: BSD-3-Clause
"""The paper experiment as a Slurm job array (scripts/slurm/array.sbatch), on a
one-node cluster this test starts itself (munged, slurmctld and slurmd from Debian's
munge and slurm-wlm packages, all their files in a temporary folder, on free ports)
and stops again: one array task per seed and query, and its outputs byte for byte
those of `make -j2` for the same settings. Skipped, with the reason, where the
daemons are not installed or cannot start."""
import filecmp
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "cli"))
from common import BIN, SANITIZED, SOURCE  # noqa: E402

DAEMONS = ("munged", "slurmctld", "slurmd", "sbatch", "sinfo", "scontrol")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def missing_daemons():
    return [d for d in DAEMONS if shutil.which(d) is None and not os.path.exists(f"/usr/sbin/{d}")]


def tool(name):
    return shutil.which(name) or f"/usr/sbin/{name}"


class OneNodeCluster:
    """munged, slurmctld and slurmd of one node, everything under `root`."""

    def __init__(self, root):
        self.root = root
        self.env = dict(os.environ, SLURM_CONF=os.path.join(root, "slurm.conf"))
        self.started = []

    def path(self, *parts):
        return os.path.join(self.root, *parts)

    def log(self):
        text = []
        for name in ("munged.log", "slurmctld.log", "slurmd.log"):
            if os.path.exists(self.path("log", name)):
                with open(self.path("log", name), errors="replace") as f:
                    text.append(f"--- {name}\n" + "".join(f.readlines()[-15:]))
        return "\n".join(text)

    def start(self):
        """None when the node is up and idle, else why not."""
        for d in ("state", "spool", "log"):
            os.makedirs(self.path(d))
        with open(self.path("munge.key"), "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(self.path("munge.key"), 0o400)
        run = subprocess.run([tool("munged"), "--force", f"--key-file={self.path('munge.key')}",
                              f"--socket={self.path('munge.socket')}", f"--pid-file={self.path('munged.pid')}",
                              f"--log-file={self.path('log', 'munged.log')}", f"--seed-file={self.path('munged.seed')}"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            return "munged did not start: " + run.stderr.strip()
        self.started.append("munged")
        node = socket.gethostname().split(".")[0]
        user = "root" if os.geteuid() == 0 else os.environ.get("USER", "root")
        conf = f"""ClusterName=tsmtest
SlurmctldHost={node}
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
SlurmUser={user}
SlurmdUser={user}
AuthType=auth/munge
AuthInfo=socket={self.path('munge.socket')}
CredType=cred/munge
StateSaveLocation={self.path('state')}
SlurmdSpoolDir={self.path('spool')}
SlurmctldPidFile={self.path('slurmctld.pid')}
SlurmdPidFile={self.path('slurmd.pid')}
SlurmctldLogFile={self.path('log', 'slurmctld.log')}
SlurmdLogFile={self.path('log', 'slurmd.log')}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
MailProg=/bin/true
NodeName={node} CPUs={os.cpu_count() or 1} State=UNKNOWN
PartitionName=tsm Nodes=ALL Default=YES MaxTime=INFINITE State=UP
"""
        with open(self.path("slurm.conf"), "w") as f:
            f.write(conf)
        for daemon in ("slurmctld", "slurmd"):
            run = subprocess.run([tool(daemon), "-f", self.path("slurm.conf")], env=self.env,
                                 capture_output=True, text=True)
            if run.returncode != 0:
                return f"{daemon} did not start: {run.stderr.strip()}\n{self.log()}"
            self.started.append(daemon)
        deadline = time.time() + 30
        while time.time() < deadline:
            state = subprocess.run([tool("sinfo"), "-h", "-o", "%T"], env=self.env, capture_output=True, text=True)
            if state.returncode == 0 and state.stdout.strip() == "idle":
                return None
            time.sleep(0.5)
        return "the node did not become idle within 30 s\n" + self.log()

    def stop(self):
        if "slurmctld" in self.started:
            subprocess.run([tool("scontrol"), "shutdown"], env=self.env, capture_output=True)
        deadline = time.time() + 15
        for pid_file in ("slurmd.pid", "slurmctld.pid"):
            while os.path.exists(self.path(pid_file)) and time.time() < deadline:
                time.sleep(0.2)
            if os.path.exists(self.path(pid_file)):  # still up: stopped the hard way
                with open(self.path(pid_file)) as f:
                    pid = f.read().strip()
                if pid.isdigit():
                    subprocess.run(["kill", pid], capture_output=True)
        if "munged" in self.started:
            subprocess.run([tool("munged"), "--stop", f"--socket={self.path('munge.socket')}"], capture_output=True)


# The one thing two runs of the experiment do not share: how long the searches took
# (metric-refine's report in curves/*.txt, the timing column of results.md).
TIMING = re.compile(r"\b\d+(?:\.\d+)?(?:e-?\d+)? (?:s|ms)\b")


def same(a, b):
    """Byte for byte, or (for the reports that carry timings) once those are masked."""
    if filecmp.cmp(a, b, shallow=False):
        return True
    if not (a.endswith(".txt") or a.endswith(".md")):
        return False
    with open(a) as fa, open(b) as fb:
        return TIMING.sub("<time>", fa.read()) == TIMING.sub("<time>", fb.read())


def tree(folder):
    out = []
    for top, _, files in os.walk(folder):
        out += [os.path.relpath(os.path.join(top, f), folder) for f in files]
    return sorted(out)


class SlurmArray(unittest.TestCase):
    """One cluster for both experiments, started once."""

    @classmethod
    def setUpClass(cls):
        cls.why = None
        if SANITIZED:
            cls.why = "not under the sanitizers (Make and Slurm are not theirs to check)"
            return
        missing = missing_daemons()
        if missing:
            cls.why = "not installed here (" + ", ".join(missing) + "; Debian: slurm-wlm, munge)"
            return
        cls.work = tempfile.TemporaryDirectory(prefix="tsm-slurm-")
        cls.cluster = OneNodeCluster(os.path.join(cls.work.name, "cluster"))
        why = cls.cluster.start()
        if why:
            cls.cluster.stop()
            cls.work.cleanup()
            cls.why = "the one-node cluster cannot start here: " + why

    @classmethod
    def tearDownClass(cls):
        if cls.why is None:
            cls.cluster.stop()
            cls.work.cleanup()

    def setUp(self):
        if self.why:
            self.skipTest("slurm: " + self.why)

    def array_against_make(self, name, makefile, settings, make_args, expected, make_env=None):
        """Runs `settings` as one array job and by make -j2; returns the files compared.
        `make_env`: make variables given in the environment (a value with spaces:
        sbatch passes the environment on to the tasks)."""
        work = os.path.join(self.work.name, name)
        os.makedirs(work)
        by_slurm = os.path.join(work, "slurm")
        env = dict(self.cluster.env, TSM_MAKE_ARGS=make_args, **(make_env or {}))
        submit = subprocess.run(
            ["sbatch", "--wait", f"--array=0-{len(settings) - 1}", f"--output={work}/task-%a.log",
             os.path.join(SOURCE, "scripts", "slurm", "array.sbatch"), makefile, by_slurm] + settings,
            env=env, capture_output=True, text=True, timeout=900)
        logs = "".join(open(os.path.join(work, f)).read() for f in sorted(os.listdir(work)) if f.endswith(".log"))
        self.assertEqual(submit.returncode, 0, submit.stdout + submit.stderr + logs + self.cluster.log())
        # The same settings by make -j2, one after the other.
        by_make = os.path.join(work, "make")
        for setting in settings:
            seed, _, query = setting.partition(":")
            folder = os.path.join(by_make, f"seed-{seed}" + (f"-query-{query}" if query else ""))
            args = ["make", "-f", makefile, f"OUT={folder}", f"SEED={seed}"] + ([f"QUERY={query}"] if query else [])
            run = subprocess.run(args + make_args.split() + ["-j2"], env=dict(os.environ, **(make_env or {})),
                                 capture_output=True, text=True, timeout=900)
            self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
        self.assertEqual(sorted(os.listdir(by_slurm)), expected)
        files = tree(by_make)
        self.assertEqual(tree(by_slurm), files)
        differ = [f for f in files if not same(os.path.join(by_slurm, f), os.path.join(by_make, f))]
        self.assertEqual(differ, [], "outputs that differ between the Slurm array and make -j2")
        return by_make, files

    def test_paper_experiment_as_an_array_matches_make(self):
        # Seed 1 at the paper's test query (6, 2.5); seed 2 at (7, 2).
        by_make, files = self.array_against_make(
            "paper", os.path.join(SOURCE, "scripts", "paper.mk"), ["1", "2:7,2"],
            f"BIN={os.path.abspath(BIN)} PLOTS=0 HELD_OUT=8", ["seed-1", "seed-2-query-7,2"])
        self.assertIn("seed-2-query-7,2/results.md", files)
        # The two tasks did different work: the seed and the query reach the outputs.
        for name in ("queries.csv", "a-1-refined.json"):  # the held-out queries; the refinement at the test query
            self.assertFalse(filecmp.cmp(os.path.join(by_make, "seed-1", name),
                                         os.path.join(by_make, "seed-2-query-7,2", name), shallow=False), name)

    def test_generalization_benchmark_as_an_array_matches_make(self):
        # As cli/test_generalize runs it: the paper and three-sub-task tasks, three methods.
        by_make, files = self.array_against_make(
            "generalize", os.path.join(SOURCE, "scripts", "generalize.mk"), ["1", "2"],
            f"BIN={os.path.abspath(BIN)} PLOTS=0 LASA=/nonexistent SIM_TASKS=paper HELD_OUT_paper=6",
            ["seed-1", "seed-2"], {"METHODS": "tsm isotropic-ll gp"})
        self.assertIn("seed-2/table.md", files)
        self.assertFalse(filecmp.cmp(os.path.join(by_make, "seed-1", "paper", "queries.csv"),
                                     os.path.join(by_make, "seed-2", "paper", "queries.csv"), shallow=False))


if __name__ == "__main__":
    # Exit 77 (ctest: skipped) when every test was skipped, with the reason printed.
    result = unittest.main(verbosity=2, exit=False).result
    if not result.wasSuccessful():
        sys.exit(1)
    sys.exit(77 if result.testsRun and len(result.skipped) == result.testsRun else 0)
