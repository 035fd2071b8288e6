"""The repository stands alone: no file in it reads or names a folder beside the checkout.

A user gets the repository and nothing else, so the tests, CMake, scripts and docs may not
reach for files outside it (the physics contract is docs/physics.md, the benchmark bed is made
by `granlift bench-bed`). Every tracked file (or, outside a git checkout, every file but build
outputs) is searched for the names of such places.
"""

import os
import subprocess
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# Written in pieces so that this file does not name them itself.
FORBIDDEN = ["..", "/shared"], ["shared", "/bench/"], ["SPEC", ".md"], ["VALIDATION", ".md"]
SKIP_DIRS = {".git", "__pycache__"}


def repository_files():
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z", "--cached", "--others", "--exclude-standard"], capture_output=True,
                             check=True).stdout
        return [ROOT / f for f in out.decode().split("\0") if f]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for top, dirs, names in os.walk(ROOT):
            dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.startswith(("build", "out"))]
            files += [Path(top) / n for n in names]
        return files


class RepositoryStandsAlone(unittest.TestCase):
    def test_no_file_names_a_folder_beside_the_checkout(self):
        files = repository_files()
        self.assertGreater(len(files), 50, "the repository's files were not found")
        found = []
        for path in files:
            if not path.is_file():
                continue
            text = path.read_bytes().decode("utf-8", errors="replace")
            for parts in FORBIDDEN:
                needle = "".join(parts)
                for lineno, line in enumerate(text.splitlines(), start=1):
                    if needle in line:
                        found.append(f"{path.relative_to(ROOT)}:{lineno}: names '{needle}'")
        self.assertEqual(found, [], "\n".join(found))

    def test_the_physics_contract_is_in_the_repository(self):
        physics = ROOT / "docs" / "physics.md"
        self.assertTrue(physics.is_file())
        text = physics.read_text(encoding="utf-8")
        for heading in ["## 1. Frame", "## 2. Grains and contact law", "## 3. The study protocol",
                        "## 4. Measured quantities", "## 6. Closed forms"]:
            self.assertIn(heading, text)
        for doc in ["README.md", "ARCHITECTURE.md"]:
            self.assertIn("docs/physics.md", (ROOT / doc).read_text(encoding="utf-8"), doc)


if __name__ == "__main__":
    unittest.main()
