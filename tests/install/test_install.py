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


def loaded_libtsm(program):
    """The file the dynamic loader takes libtsm.so from for `program` (ldd), resolved."""
    r = subprocess.run(["ldd", program], capture_output=True, text=True)
    for line in r.stdout.splitlines():
        if line.strip().startswith("libtsm.so"):
            return os.path.realpath(line.split("=>", 1)[1].split("(", 1)[0].strip())
    return None


class Install(unittest.TestCase):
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
            out = os.path.join(d, "consumer")
            r = subprocess.run(["cmake", "-S", os.path.join(SOURCE, "tests", "install", "consumer"), "-B", out,
                                f"-DCMAKE_PREFIX_PATH={prefix}", "-DCMAKE_BUILD_TYPE=Release"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            r = subprocess.run(["cmake", "--build", out, "-j2"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            r = subprocess.run([os.path.join(out, "consumer")], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertAlmostEqual(float(r.stdout), 1.5, places=3)
            # A shared build (scripts/test's first pass) installs libtsm.so, and the
            # consumer runs against that file, not a copy linked in; a static build's
            # consumer needs no libtsm at run time.
            needed = subprocess.run(["readelf", "-d", os.path.join(out, "consumer")], capture_output=True,
                                    text=True).stdout
            if shared_build():
                self.assertIn("[libtsm.so", needed)
                installed = os.path.realpath(os.path.join(prefix, "lib", "libtsm.so"))
                self.assertTrue(os.path.isfile(installed))
                for program in (os.path.join(out, "consumer"), os.path.join(prefix, "bin", "blend"),
                                os.path.join(prefix, "bin", "metric-init")):
                    self.assertEqual(loaded_libtsm(program), installed, program)
            else:
                self.assertNotIn("libtsm", needed)
                self.assertTrue(glob.glob(os.path.join(prefix, "lib", "libtsm.a")))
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
