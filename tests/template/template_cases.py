"""Template test cases shared by the fixtures and the tests."""

from pipeline.parse.spec import GarmentSpec, NamedColor


def make_spec(category: str, **fields) -> GarmentSpec:
    values = dict(
        prompt=f"a {category}",
        category=category,
        colors=(NamedColor("red", (0.8, 0.1, 0.1)),),
        material="cotton",
        pattern="solid",
        details=(),
        sleeve_length="none",
        length="hip",
        fit="regular",
    )
    values.update(fields)
    return GarmentSpec(**values)


CASES = {
    "t-shirt": ("t-shirt", dict(sleeve_length="short")),
    "long-sleeve shirt": ("long-sleeve shirt", dict(sleeve_length="long")),
    "tank top": ("tank top", dict(sleeve_length="none")),
    "hoodie": ("hoodie", dict(sleeve_length="long", fit="loose")),
    "dress sleeveless": ("dress", dict(sleeve_length="none", length="knee")),
    "dress sleeved": ("dress", dict(sleeve_length="short", length="floor")),
    "skirt": ("skirt", dict(length="mini")),
    "trousers": ("trousers", dict(length="ankle")),
    "shorts": ("shorts", dict(length="mini", fit="loose")),
    "jumpsuit": ("jumpsuit", dict(sleeve_length="short", length="ankle")),
    "t-shirt tight": ("t-shirt", dict(sleeve_length="short", fit="tight")),
    "t-shirt loose": ("t-shirt", dict(sleeve_length="short", fit="loose")),
    "dress mini": ("dress", dict(sleeve_length="none", length="mini")),
}
