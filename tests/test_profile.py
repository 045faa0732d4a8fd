"""The robot profile: the bundled Smart5 SiX, errors naming file and field, a second model."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pydantic
import pytest

from c5g_client.profile import BUNDLED_PROFILE, load_profile
from comau_description.kinematics import forward
from lpc.errors import ProfileError

BUNDLED_URDF = BUNDLED_PROFILE.parent / "smart5_six.urdf"


def bundled_data() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(BUNDLED_PROFILE.read_text(encoding="utf-8"))
    return data


def write_profile(tmp_path: Path, data: dict[str, Any], urdf_text: str | None = None) -> Path:
    """A profile file in tmp_path with its own copy of the URDF (optionally edited)."""
    urdf = tmp_path / "robot.urdf"
    if urdf_text is None:
        shutil.copy(BUNDLED_URDF, urdf)
    else:
        urdf.write_text(urdf_text, encoding="utf-8")
    data = {**data, "urdf": "robot.urdf"} if "urdf" in data else data
    path = tmp_path / "robot.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_bundled_profile_has_the_tables_values() -> None:
    profile = load_profile()
    assert profile.joint_names == tuple(f"joint_{i}" for i in range(1, 7))
    np.testing.assert_allclose(
        np.degrees(profile.position_min_rad), (-170, -85, -170, -210, -130, -2700)
    )
    np.testing.assert_allclose(np.degrees(profile.position_max_rad), (170, 155, 0, 210, 130, 2700))
    np.testing.assert_allclose(
        np.degrees(profile.max_velocity_rad_s), (140, 160, 170, 450, 375, 550)
    )
    np.testing.assert_allclose(
        np.degrees(profile.max_acceleration_rad_s2), (280, 320, 340, 700, 750, 1100)
    )
    np.testing.assert_allclose(np.degrees(profile.home_rad), (0, 0, -90, 0, 90, 0))
    assert profile.urdf_path == BUNDLED_URDF
    assert profile.urdf_path.is_absolute()
    for array in (profile.position_min_rad, profile.home_rad, profile.max_jerk_rad_s3):
        assert array.dtype == np.float64
        assert array.shape == (6,)


def test_bundled_jerk_is_ten_times_the_acceleration_per_second() -> None:
    profile = load_profile()
    assert profile.jerk_factor_per_s == 10.0
    assert "jerk" in profile.jerk_note
    np.testing.assert_allclose(profile.max_jerk_rad_s3, 10.0 * profile.max_acceleration_rad_s2)


def test_jerk_is_configurable() -> None:
    profile = load_profile()
    assert np.all(np.isinf(profile.with_jerk_factor(None).max_jerk_rad_s3))
    np.testing.assert_allclose(
        profile.with_jerk_factor(4.0).max_jerk_rad_s3, 4.0 * profile.max_acceleration_rad_s2
    )


def test_explicit_jerk_per_axis(tmp_path: Path) -> None:
    data = bundled_data()
    data["jerk_factor_per_s"] = None
    data["max_jerk_deg_s3"] = [1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0]
    profile = load_profile(write_profile(tmp_path, data))
    np.testing.assert_allclose(np.degrees(profile.max_jerk_rad_s3), data["max_jerk_deg_s3"])


def test_no_jerk_given_means_acceleration_limited(tmp_path: Path) -> None:
    data = bundled_data()
    del data["jerk_factor_per_s"]
    profile = load_profile(write_profile(tmp_path, data))
    assert np.all(np.isinf(profile.max_jerk_rad_s3))


def test_profile_is_frozen_and_its_arrays_read_only() -> None:
    profile = load_profile()
    with pytest.raises(pydantic.ValidationError):
        profile.name = "other"  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        profile.position_max_rad[0] = 10.0


def test_a_second_model_is_a_new_file_not_new_code(tmp_path: Path) -> None:
    """A made-up smaller variant: other limits, other geometry, its own URDF."""
    data = bundled_data()
    data["name"] = "Comau Smart5 SiX variant"
    data["position_min_deg"] = [-160.0, -80.0, -160.0, -200.0, -120.0, -360.0]
    data["position_max_deg"] = [160.0, 150.0, 0.0, 200.0, 120.0, 360.0]
    data["max_velocity_deg_s"] = [100.0, 100.0, 100.0, 300.0, 300.0, 400.0]
    data["jerk_factor_per_s"] = 5.0
    data["geometry"] = {**data["geometry"], "c2_m": 0.5, "c3_m": 0.55}
    urdf = BUNDLED_URDF.read_text(encoding="utf-8")
    for axis in range(6):
        for attribute, old, new in (
            ("lower", bundled_data()["position_min_deg"], data["position_min_deg"]),
            ("upper", bundled_data()["position_max_deg"], data["position_max_deg"]),
            ("velocity", bundled_data()["max_velocity_deg_s"], data["max_velocity_deg_s"]),
        ):
            urdf = urdf.replace(
                f'{attribute}="{math.radians(old[axis]):.9f}"',
                f'{attribute}="{math.radians(new[axis]):.9f}"',
                1,
            )
    urdf = urdf.replace(
        '<origin xyz="0 0 0.59" rpy="0 0 0"/>', '<origin xyz="0 0 0.5" rpy="0 0 0"/>'
    )
    urdf = urdf.replace('<origin xyz="0.64707 0 0"', '<origin xyz="0.55 0 0"')
    profile = load_profile(write_profile(tmp_path, data, urdf))
    assert profile.name == "Comau Smart5 SiX variant"
    assert profile.urdf_path == tmp_path / "robot.urdf"
    np.testing.assert_allclose(np.degrees(profile.position_max_rad)[5], 360.0)
    np.testing.assert_allclose(profile.max_jerk_rad_s3, 5.0 * profile.max_acceleration_rad_s2)
    position, _ = forward(np.zeros(6), profile.geometry)
    np.testing.assert_allclose(position, (0.02, 0.0, 0.45 + 0.5 + 0.55 + 0.095))


def test_geometry_that_disagrees_with_the_urdf_is_refused(tmp_path: Path) -> None:
    data = bundled_data()
    data["geometry"] = {**data["geometry"], "c2_m": 0.6}
    path = write_profile(tmp_path, data)
    with pytest.raises(ProfileError, match=r"geometry disagrees with the URDF .* 10\.\d+ mm"):
        load_profile(path)


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ('<axis xyz="0 -1 0"/>', '<axis xyz="0 1 0"/>'),
        ('<axis xyz="-1 0 0"/>', '<axis xyz="1 0 0"/>'),
        ('<origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>', '<origin xyz="0 0 0" rpy="0 0 0"/>'),
    ],
    ids=["joint-3-direction", "joint-4-direction", "flange-frame"],
)
def test_urdf_axis_or_frame_that_disagrees_with_the_geometry_is_refused(
    tmp_path: Path, old: str, new: str
) -> None:
    urdf = BUNDLED_URDF.read_text(encoding="utf-8")
    assert old in urdf
    path = write_profile(tmp_path, bundled_data(), urdf.replace(old, new, 1))
    with pytest.raises(ProfileError, match="geometry disagrees with the URDF"):
        load_profile(path)


def test_bundled_urdf_has_the_spec_links_joints_and_axes() -> None:
    import xml.etree.ElementTree as ET

    root = ET.parse(BUNDLED_URDF).getroot()
    links = [link.get("name") for link in root.iter("link")]
    assert links[:8] == ["world", "base_comau", *(f"axes_{i}" for i in range(1, 7))]
    joints = {joint.get("name"): joint for joint in root.iter("joint")}
    base = joints["world_to_base"]
    assert base.get("type") == "fixed"
    assert base.find("parent").get("link") == "world"  # type: ignore[union-attr]
    assert base.find("child").get("link") == "base_comau"  # type: ignore[union-attr]
    axes = {"joint_1": "0 0 -1", "joint_2": "0 1 0", "joint_3": "0 -1 0"}
    axes |= {"joint_4": "-1 0 0", "joint_5": "0 1 0", "joint_6": "-1 0 0"}
    for index, (name, axis) in enumerate(axes.items(), start=1):
        joint = joints[name]
        assert joint.get("type") == "revolute"
        assert joint.find("axis").get("xyz") == axis  # type: ignore[union-attr]
        assert joint.find("child").get("link") == f"axes_{index}"  # type: ignore[union-attr]


def test_missing_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.json"
    with pytest.raises(ProfileError, match=r"nope\.json"):
        load_profile(path)


def test_invalid_json_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text("{not json", encoding="utf-8")
    with pytest.raises(ProfileError, match=r"broken\.json.*JSON"):
        load_profile(path)


def _edit(data: dict[str, Any], field: str, value: Any) -> dict[str, Any]:
    data = dict(data)
    if value is _DELETE:
        del data[field]
    else:
        data[field] = value
    return data


_DELETE = object()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("position_min_deg", [-170.0, -85.0, -170.0, -210.0, -130.0], "position_min_deg"),
        ("position_max_deg", [170.0, 155.0, -170.0, 210.0, 130.0, 2700.0], "position_min_deg"),
        ("max_velocity_deg_s", [140.0, 160.0, 0.0, 450.0, 375.0, 550.0], "max_velocity_deg_s"),
        (
            "max_acceleration_deg_s2",
            [280.0, -320.0, 340.0, 700.0, 750.0, 1100.0],
            "max_acceleration_deg_s2",
        ),
        ("home_deg", [0.0, 0.0, 10.0, 0.0, 90.0, 0.0], "home_deg"),
        ("home_deg", [0.0, 0.0, "nan", 0.0, 90.0, 0.0], "home_deg"),
        ("jerk_factor_per_s", -1.0, "jerk_factor_per_s"),
        ("max_jerk_deg_s3", [1.0] * 6, "not both"),
        ("joint_names", ["joint_1"] * 6, "joint_names"),
        ("joint_names", ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "j6"], "j6"),
        ("urdf", "missing.urdf", "urdf"),
        ("flange_link", "tool0", "flange_link"),
        ("geometry", {"a1_m": 0.15}, "geometry"),
        ("colour", "orange", "colour"),
        ("name", _DELETE, "name"),
    ],
    ids=[
        "five-values",
        "min-not-below-max",
        "zero-speed",
        "negative-acceleration",
        "home-outside-limits",
        "home-nan",
        "negative-jerk",
        "two-jerk-choices",
        "repeated-joint-names",
        "joint-not-in-urdf",
        "urdf-missing",
        "flange-not-in-urdf",
        "geometry-incomplete",
        "unknown-field",
        "missing-field",
    ],
)
def test_bad_profile_raises_naming_file_and_field(
    tmp_path: Path, field: str, value: Any, message: str
) -> None:
    data = _edit(bundled_data(), field, value)
    urdf_value = data.get("urdf")
    path = write_profile(tmp_path, data)
    if field == "urdf":
        data["urdf"] = urdf_value
        path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    assert str(path) in str(info.value)
    assert message in str(info.value)
    assert isinstance(info.value.__cause__, pydantic.ValidationError)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('lower="-1.483529864"', 'lower="-1.5"', "position_min_deg[1]"),
        ('upper="0.000000000"', 'upper="0.1"', "position_max_deg[2]"),
        ('velocity="9.599310886"', 'velocity="9.0"', "max_velocity_deg_s[5]"),
        (
            '<joint name="joint_4" type="revolute">',
            '<joint name="joint_4" type="continuous">',
            "joint_4",
        ),
        ("</robot>", "", "cannot be parsed"),
    ],
    ids=["lower-limit", "upper-limit", "velocity", "joint-type", "broken-xml"],
)
def test_urdf_that_disagrees_with_the_profile_is_refused(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    urdf = BUNDLED_URDF.read_text(encoding="utf-8")
    assert old in urdf
    path = write_profile(tmp_path, bundled_data(), urdf.replace(old, new, 1))
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    assert str(path) in str(info.value)
    assert message in str(info.value)
