"""Region manifests (CSV/YAML) and a grey 16-bit analysis."""

from __future__ import annotations

import numpy as np
import pytest

from camchar.colour.analyse import analyse
from camchar.colour.images import write_image
from camchar.colour.manifest import parse_manifest, read_manifest, write_manifest
from camchar.errors import InputError

CSV = "# comment\nimage,camera,distance_m,lighting,label,x,y,w,h\na.png,cam,0.5,dark,top,1,2,3,4\n"


def test_csv_and_yaml_agree(tmp_path):
    (tmp_path / "m.yaml").write_text(
        "regions:\n"
        "  - {image: a.png, camera: cam, distance_m: 0.5, lighting: dark, label: top, x: 1, y: 2, w: 3, h: 4}\n")
    assert read_manifest(tmp_path / "m.yaml") == parse_manifest(CSV, "m.csv")
    r = parse_manifest(CSV, "m.csv")
    write_manifest(tmp_path / "back.csv", r)
    assert read_manifest(tmp_path / "back.csv") == r
    with pytest.raises(Exception):
        write_manifest(tmp_path / "back.csv", r)   # no overwrite without force


@pytest.mark.parametrize("text, msg, line", [
    ("image,camera,label,x,y,w,h\n", "lacks distance_m, lighting", 1),
    ("image,camera,distance_m,lighting,label,x,y,w,h\na.png,c,1,room,top,1,2,0,4\n", "empty region", 2),
    ("image,camera,distance_m,lighting,label,x,y,w,h\na.png,c,far,room,top,1,2,3,4\n", "distance_m", 2),
    ("image,camera,distance_m,lighting,label,x,y,w,h,kind\na.png,c,1,room,top,1,2,3,4,lamp\n", "kind", 2),
])
def test_bad_manifests(text, msg, line):
    with pytest.raises(InputError, match=msg) as e:
        parse_manifest(text, "m.csv")
    assert e.value.line == line


def test_bad_yaml(tmp_path):
    (tmp_path / "m.yaml").write_text("regions: [\n")
    with pytest.raises(InputError, match="YAML"):
        read_manifest(tmp_path / "m.yaml")


def test_grey_sixteen_bit_analysis(tmp_path):
    img = np.full((30, 40), 1000, np.uint16)
    img[10:13, 20:23] = [[60000, 65535, 60000], [65535, 65535, 65535], [60000, 65535, 60000]]
    write_image(tmp_path / "g.png", img)
    (tmp_path / "manifest.csv").write_text(
        "image,camera,distance_m,lighting,label,x,y,w,h\ng.png,mono,1.0,dark,led,20,10,3,3\n")
    doc = analyse(tmp_path, tmp_path / "out", plots=False)
    ch = doc["regions"][0]["channels"]["V"]
    assert ch["median"] == 65535 and ch["count"] == 9
    assert ch["saturated_fraction"] == pytest.approx(5 / 9)     # 65535 >= 64250 > 60000
    assert doc["tables"]["summary"][0]["channel"] == "V" and doc["separability"] == {}
