#!/usr/bin/python3
"""The README's key tables and the config fuzzer's dictionary against the configs' own tables.

`granlift keys run|study|campaign|summary` print every key from the field tables the parsers
read (src/granlift/io/config_table.hpp). The README holds each output between the markers
`<!-- granlift keys WHICH: ... -->` and `<!-- end granlift keys -->`; tests/fuzz/config.dict must
name every section and key. Fails with the difference; regenerate a README table with
`granlift keys WHICH`.

Usage: readme_keys.py --binary build/granlift
"""
import argparse
import difflib
import pathlib
import re
import subprocess
import sys
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BINARY = None


def keys_output(which):
    return subprocess.run([BINARY, "keys", which], capture_output=True, text=True,
                          check=True).stdout


def readme_block(which):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- granlift keys %s:[^\n]*-->\n(.*?)<!-- end granlift keys -->" % which,
                  text, re.S)
    return m.group(1) if m else None


def table_keys(markdown):
    """(section, key) of every row `| `section.key` | ...`."""
    return [tuple(m.groups()) for m in re.finditer(r"^\| `([a-z_]+)\.([A-Za-z_]+)` \|", markdown,
                                                   re.M)]


class ReadmeKeys(unittest.TestCase):
    def test_readme_tables_are_the_schema(self):
        for which, at_least in (("run", 10), ("study", 10), ("campaign", 3), ("summary", 40)):
            with self.subTest(config=which):
                expected = keys_output(which)
                self.assertGreater(len(re.findall(r"^\| `", expected, re.M)), at_least)
                actual = readme_block(which)
                self.assertIsNotNone(actual, f"README.md has no `granlift keys {which}` block")
                diff = "".join(difflib.unified_diff(actual.splitlines(True),
                                                    expected.splitlines(True), "README.md",
                                                    f"granlift keys {which}"))
                self.assertEqual(actual, expected, "\n" + diff)

    def test_fuzz_dictionary_names_every_section_and_key(self):
        words = set(re.findall(r'^"(.*)"$',
                               (ROOT / "tests/fuzz/config.dict").read_text(encoding="utf-8"),
                               re.M))
        for which in ("run", "study"):
            for section, key in table_keys(keys_output(which)):
                with self.subTest(key=f"{section}.{key}"):
                    self.assertIn(f"[{section}]", words)
                    self.assertIn(f"{key} = ", words)


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--binary", required=True)
    args, rest = parser.parse_known_args()
    BINARY = args.binary
    unittest.main(argv=[sys.argv[0]] + rest)
