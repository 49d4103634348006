# SPDX-License-Identifier: BSD-3-Clause
"""cmake --install puts the tools, library, headers, schemas, man pages and the CMake
package in place; a project outside tsm builds against it with find_package(tsm)
and calls the blender."""
import glob
import os
import subprocess
import sys
import tempfile
import unittest

BUILD = os.environ["TSM_BUILD_DIR"]
SOURCE = os.environ["TSM_SOURCE_DIR"]


def shared_build():
    with open(os.path.join(BUILD, "CMakeCache.txt")) as f:
        for line in f:
            if line.startswith("BUILD_SHARED_LIBS:"):
                return line.strip().split("=", 1)[1].upper() in ("ON", "1", "TRUE", "YES")
    return False


def loaded_libtsm(program, name="libtsm.so"):
    """The file the dynamic loader takes NAME (libtsm.so) from for `program` (ldd), resolved."""
    r = subprocess.run(["ldd", program], capture_output=True, text=True)
    for line in r.stdout.splitlines():
        if line.strip().startswith(name):
            return os.path.realpath(line.split("=>", 1)[1].split("(", 1)[0].strip())
    return None


class Install(unittest.TestCase):
    def embed_example(self, d, prefix):
        """examples/embed, as installed: built against the prefix, it loads the files the
        installed tools wrote, blends at 1 kHz to the offline blend's end, and fails as
        the tools do."""
        example = os.path.join(prefix, "share", "doc", "tsm", "examples", "embed")
        self.assertTrue(os.path.exists(os.path.join(example, "main.cpp")))
        out = os.path.join(d, "embed")
        for args in (["cmake", "-S", example, "-B", out, f"-DCMAKE_PREFIX_PATH={prefix}", "-DCMAKE_BUILD_TYPE=Release"],
                     ["cmake", "--build", out, "-j2"]):
            r = subprocess.run(args, capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        bin_ = os.path.join(prefix, "bin")
        files = os.path.join(d, "files")
        for args in (["simulate-lwr", "demos", os.path.join(prefix, "share", "tsm", "tasks", "paper-synthetic.yaml"),
                      "-o", os.path.join(files, "demos")],
                     ["dmp-fit", os.path.join(files, "demos", "dataset.json"), "-o", os.path.join(files, "dmps.json"), "-q"],
                     ["metric-init", os.path.join(files, "dmps.json"), "-o", os.path.join(files, "metric.json"), "-q"],
                     ["blend", os.path.join(files, "dmps.json"), "--metric", os.path.join(files, "metric.json"),
                      "--query", "6,2.5", "--dt", "0.001", "-o", os.path.join(files, "blend.csv"), "-q"]):
            r = subprocess.run([os.path.join(bin_, args[0]), *args[1:]], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        program = os.path.join(out, "blend-at-1khz")
        r = subprocess.run([program, os.path.join(files, "dmps.json"), os.path.join(files, "metric.json"), "6", "2.5"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(r.stdout.startswith("t = 5.000 s: y = "), r.stdout)
        with open(os.path.join(files, "blend.csv")) as f:
            last = f.read().strip().split("\n")[-1].split(",")
        self.assertAlmostEqual(float(r.stdout.split("y = ")[1]), float(last[1]), places=6)
        # A file that is not there: exit 1, the file named; a query of the wrong length: exit 2.
        r = subprocess.run([program, os.path.join(files, "none.json"), os.path.join(files, "metric.json"), "6", "2.5"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("none.json", r.stderr)
        r = subprocess.run([program, os.path.join(files, "dmps.json"), os.path.join(files, "metric.json"), "6"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("blend-at-1khz: error:", r.stderr)

    def test_install_and_consume(self):
        with tempfile.TemporaryDirectory(prefix="tsm-install-") as d:
            prefix = os.path.join(d, "prefix")
            r = subprocess.run(["cmake", "--install", BUILD, "--prefix", prefix], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            for tool in ("dmp-fit", "dmp-rollout", "metric-init", "metric-refine", "segment", "blend", "simulate-lwr", "demo-import"):
                self.assertTrue(os.access(os.path.join(prefix, "bin", tool), os.X_OK), tool)
                if subprocess.run(["which", "help2man"], capture_output=True).returncode == 0:
                    page = os.path.join(prefix, "share", "man", "man1", tool + ".1")
                    self.assertTrue(os.path.exists(page), tool)
                    with open(page) as f:
                        text = f.read()
                    # A NAME line that says what the tool does, and the sections help2man
                    # takes from tools/man/common.h2m.
                    name = text.split(".SH NAME\n", 1)[1].split("\n", 1)[0]
                    self.assertTrue(name.startswith(tool + " \\- "), name)
                    self.assertNotIn("(tsm:", name)
                    for section in ("EXIT STATUS", "FILES", "SEE ALSO"):
                        self.assertIn(f'.SH "{section}"' if " " in section else f".SH {section}", text, tool)
            self.assertTrue(os.path.exists(os.path.join(prefix, "include", "tsm", "blend", "blender.hpp")))
            for page in ("man7/tsm.7", "man5/tsm-formats.5"):
                path = os.path.join(prefix, "share", "man", page)
                self.assertTrue(os.path.exists(path), path)
                r = subprocess.run(["groff", "-man", "-Tutf8", "-ww", "-z", path], capture_output=True, text=True)
                self.assertEqual((r.returncode, r.stderr), (0, ""), path)
            self.assertTrue(os.path.exists(os.path.join(prefix, "share", "tsm", "schemas", "metric.schema.json")))
            self.assertTrue(os.path.exists(os.path.join(prefix, "lib", "cmake", "tsm", "tsmConfig.cmake")))
            # The core consumer with nlohmann-json and yaml-cpp out of reach: their packages
            # cannot be found, and their headers stand behind poisoned copies that fail
            # to compile, searched before /usr/include.
            poison = os.path.join(d, "poison")
            for header in ("nlohmann/json.hpp", "nlohmann/json_fwd.hpp", "yaml-cpp/yaml.h"):
                os.makedirs(os.path.dirname(os.path.join(poison, header)), exist_ok=True)
                with open(os.path.join(poison, header), "w") as f:
                    f.write(f'#error "tsm::core reached {header}"\n')
            out = os.path.join(d, "consumer")
            r = subprocess.run(["cmake", "-S", os.path.join(SOURCE, "tests", "install", "consumer"), "-B", out,
                                f"-DCMAKE_PREFIX_PATH={prefix}", "-DCMAKE_BUILD_TYPE=Release",
                                "-DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=ON", "-DCMAKE_DISABLE_FIND_PACKAGE_yaml-cpp=ON",
                                f"-DCMAKE_CXX_FLAGS=-isystem {poison}"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            r = subprocess.run(["cmake", "--build", out, "-j2"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            r = subprocess.run([os.path.join(out, "consumer")], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertAlmostEqual(float(r.stdout), 1.5, places=3)
            self.embed_example(d, prefix)
            # A shared build (scripts/test's first pass) installs libtsm.so, and the
            # consumer runs against that file, not a copy linked in; a static build's
            # consumer needs no libtsm at run time.
            needed = subprocess.run(["readelf", "-d", os.path.join(out, "consumer")], capture_output=True,
                                    text=True).stdout
            if shared_build():
                # The core consumer needs libtsm_core.so alone; the tools libtsm.so too.
                self.assertIn("[libtsm_core.so", needed)
                self.assertNotIn("[libtsm.so", needed)
                core = os.path.realpath(os.path.join(prefix, "lib", "libtsm_core.so"))
                installed = os.path.realpath(os.path.join(prefix, "lib", "libtsm.so"))
                self.assertTrue(os.path.isfile(installed) and os.path.isfile(core))
                self.assertEqual(loaded_libtsm(os.path.join(out, "consumer"), "libtsm_core.so"), core)
                for program in (os.path.join(prefix, "bin", "blend"), os.path.join(prefix, "bin", "metric-init")):
                    self.assertEqual(loaded_libtsm(program), installed, program)
                    self.assertEqual(loaded_libtsm(program, "libtsm_core.so"), core, program)
            else:
                self.assertNotIn("libtsm", needed)
                self.assertTrue(glob.glob(os.path.join(prefix, "lib", "libtsm.a")))
                self.assertTrue(glob.glob(os.path.join(prefix, "lib", "libtsm_core.a")))
            # The Python module, where the build made one: importable from the prefix.
            if glob.glob(os.path.join(BUILD, "python", "tsm*.so")):
                site = glob.glob(os.path.join(prefix, "lib", "python3*", "*-packages"))
                self.assertEqual(len(site), 1, site)
                r = subprocess.run(["/usr/bin/python3", "-c", "import tsm; print(tsm.__file__, tsm.__version__)"],
                                   capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=site[0]))
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertTrue(r.stdout.startswith(prefix), r.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
