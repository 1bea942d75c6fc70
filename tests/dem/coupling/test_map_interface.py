"""One interface to both describing-function map families, and the DF-map contract."""

import numpy as np
import pytest

from hcdamp.data.datasets.dfmap import check_dfmap, make_dfmap, map_kind
from hcdamp.data.errors import InputError
from hcdamp.dem.coupling import maps, second_harmonic, surrogate


@pytest.fixture(autouse=True)
def _no_user_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HCDAMP_CACHE", str(tmp_path))  # only the shipped maps


def test_load_map_by_kind_is_the_family_loader():
    one, two = maps.load_map(0.75, kind="one"), maps.load_map(0.75, kind="two")
    assert one.identical(surrogate.load_map(0.75)) and two.identical(second_harmonic.load_map(0.75))
    assert map_kind(one) == "one" and map_kind(two) == "two"
    assert isinstance(maps.describing_function(one), surrogate.DescribingFunction)
    assert isinstance(maps.describing_function(two), second_harmonic.SecondHarmonicFunction)


def test_registry_order_and_missing_maps():
    assert maps.find_map(0.75, kind="two")[0] == "shipped"
    assert maps.find_map(0.639, kind="two") == (None, None)  # 23 particles: one-harmonic map only
    with pytest.raises(InputError, match="surrogate build --harmonics 2 --fill 0.639"):
        maps.load_map(0.639, kind="two")
    with pytest.raises(InputError, match="map kind must be one of one, two"):
        maps.load_map(0.75, kind="three")


def test_contract_tells_the_kinds_apart_and_rejects_bad_maps():
    one, two = maps.load_map(0.75), maps.load_map(0.75, kind="two")
    check_dfmap(one, "a.h5", "one"), check_dfmap(two, "b.h5", "two"), check_dfmap(two, "b.h5")
    with pytest.raises(InputError, match="b.h5 is not a describing-function map"):
        check_dfmap(two, "b.h5", "one")
    bad = one.copy(deep=True)
    bad["mass_ratio"].values[0, 0] = np.nan
    with pytest.raises(InputError, match="c.h5: map variable mass_ratio holds non-finite values"):
        check_dfmap(bad, "c.h5")
    stamped = make_dfmap(one.copy(deep=True).assign_attrs(schema="x", schema_version=0), "one")
    assert stamped.attrs["schema"] == "describing_function" and stamped.attrs["schema_version"] == 1
