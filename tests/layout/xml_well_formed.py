#!/usr/bin/env python3
"""Every XML file in the repository is well-formed XML (strict: expat).

Fast DDS's own parser (tinyxml2) is lenient: it read a profiles file whose comment held a
double hyphen, which any strict tool (xmllint, Python, an editor's XML mode) refuses. This
keeps the files usable by those tools too.

Usage: xml_well_formed.py SOURCE_DIR
"""
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

from committed_files import committed_files


def main():
    source = Path(sys.argv[1])
    files = committed_files(source, "*.xml")
    if not files:
        print(f"no XML files under {source}: expected at least deploy/dds/convoy_profiles.xml")
        return 1
    bad = 0
    for name in files:
        try:
            ElementTree.parse(source / name)
        except ElementTree.ParseError as error:
            print(f"{name}: not well-formed XML: {error}")
            bad += 1
    print(f"{len(files) - bad} of {len(files)} XML files well-formed")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
