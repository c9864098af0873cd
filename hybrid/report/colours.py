"""The colours of the report's maps, without matplotlib: its colormaps as 8-bit lookup tables and its colour notation.

A preview is an 8-bit PNG, so a colormap is as exact as a table of its
colours rounded to 8 bits: ``LUTS[name][i]`` is
``round(matplotlib.colormaps[name](i)[:3] * 255)`` (tests/test_previews.py
holds every table to matplotlib's). :func:`colour_index` picks a table's
row as :class:`matplotlib.colors.Colormap` does for a value in [0, 1]
(below 0 the first colour, from 1 up the last), and :func:`to_rgb8` reads
the colour notations the report's labels use (``#rrggbb``, a grey level
``"0.6"``, an RGB tuple, ``tab:`` and a few named colours), handing any
other name to matplotlib, so no report of the built-in labels imports it
(about 0.4 s).
"""

from __future__ import annotations

import numpy as np

# The 8-bit RGB rows of matplotlib's colormaps, as hex (generated from matplotlib 3.11 and held to it by the tests).
_HEX = {
    "viridis": (
        "44015444025645045745055946075a46085c460a5d460b5e470d60470e61471063471164471365481467481668481769"
        "48186a481a6c481b6d481c6e481d6f481f70482071482173482374482475482576482677482878482979472a7a472c7a"
        "472d7b472e7c472f7d46307e46327e46337f463480453581453781453882443983443a83443b84433d84433e85423f85"
        "4240864241864142874144874045884046883f47883f48893e49893e4a893e4c8a3d4d8a3d4e8a3c4f8a3c508b3b518b"
        "3b528b3a538b3a548c39558c39568c38588c38598c375a8c375b8d365c8d365d8d355e8d355f8d34608d34618d33628d"
        "33638d32648e32658e31668e31678e31688e30698e306a8e2f6b8e2f6c8e2e6d8e2e6e8e2e6f8e2d708e2d718e2c718e"
        "2c728e2c738e2b748e2b758e2a768e2a778e2a788e29798e297a8e297b8e287c8e287d8e277e8e277f8e27808e26818e"
        "26828e26828e25838e25848e25858e24868e24878e23888e23898e238a8d228b8d228c8d228d8d218e8d218f8d21908d"
        "21918c20928c20928c20938c1f948c1f958b1f968b1f978b1f988b1f998a1f9a8a1e9b8a1e9c891e9d891f9e891f9f88"
        "1fa0881fa1881fa1871fa28720a38620a48621a58521a68522a78522a88423a98324aa8325ab8225ac8226ad8127ad81"
        "28ae8029af7f2ab07f2cb17e2db27d2eb37c2fb47c31b57b32b67a34b67935b77937b87838b9773aba763bbb753dbc74"
        "3fbc7340bd7242be7144bf7046c06f48c16e4ac16d4cc26c4ec36b50c46a52c56954c56856c66758c7655ac8645cc863"
        "5ec96260ca6063cb5f65cb5e67cc5c69cd5b6ccd5a6ece5870cf5773d05675d05477d1537ad1517cd2507fd34e81d34d"
        "84d44b86d54989d5488bd6468ed64590d74393d74195d84098d83e9bd93c9dd93ba0da39a2da37a5db36a8db34aadc32"
        "addc30b0dd2fb2dd2db5de2bb8de29bade28bddf26c0df25c2df23c5e021c8e020cae11fcde11dd0e11cd2e21bd5e21a"
        "d8e219dae319dde318dfe318e2e418e5e419e7e419eae51aece51befe51cf1e51df4e61ef6e620f8e621fbe723fde725"
    ),
    "RdBu_r": (
        "05306106326407346708366a09386d0a3b700c3d730d3f760e41790f437b10457e114781124984134c87144e8a15508d"
        "1752901854931956961a58991b5a9c1c5c9f1d5fa21e61a51f63a82065ab2267ac2369ad246aae266caf276eb02870b1"
        "2a71b22b73b32c75b42e77b52f79b5307ab6327cb7337eb83480b93681ba3783bb3885bc3a87bd3b88be3c8abe3e8cbf"
        "3f8ec0408fc14291c24393c34695c44997c54c99c64f9bc7529dc8569fc959a1ca5ca3cb5fa5cd62a7ce65a9cf68abd0"
        "6bacd16eaed271b0d375b2d478b4d57bb6d67eb8d781bad884bcd987beda8ac0db8dc2dc90c4dd93c6de96c7df98c8e0"
        "9bc9e09dcbe1a0cce2a2cde3a5cee3a7d0e4a9d1e5acd2e5aed3e6b1d5e7b3d6e8b6d7e8b8d8e9bbdaeabddbeac0dceb"
        "c2ddecc5dfecc7e0edcae1eecce2efcfe4efd1e5f0d2e6f0d4e6f1d5e7f1d7e8f1d8e9f1dae9f2dbeaf2ddebf2deebf2"
        "e0ecf3e1edf3e3edf3e4eef4e6eff4e7f0f4e9f0f4eaf1f5ecf2f5edf2f5eff3f5f0f4f6f2f5f6f3f5f6f5f6f7f6f7f7"
        "f7f6f6f7f5f4f8f4f2f8f3f0f8f2eff8f1edf9f0ebf9efe9f9eee7f9ede5f9ebe3faeae1fae9dffae8defae7dcfbe6da"
        "fbe5d8fbe4d6fbe3d4fce2d2fce0d0fcdfcffcdecdfdddcbfddcc9fddbc7fdd9c4fcd7c2fcd5bffcd3bcfbd0b9fbceb7"
        "fbccb4facab1fac8aff9c6acf9c4a9f9c2a7f8bfa4f8bda1f8bb9ef7b99cf7b799f7b596f6b394f6b191f6af8ef5ac8b"
        "f5aa89f5a886f4a683f3a481f2a17ff19e7df09c7bef9979ee9677ec9374eb9172ea8e70e98b6ee8896ce6866ae58368"
        "e48066e37e64e27b62e17860df765ede735cdd7059dc6e57db6b55da6853d86551d7634fd6604dd55d4cd35a4ad25849"
        "d05548cf5246ce4f45cc4c44cb4942c94741c84440c6413ec53e3dc43b3cc2383ac13639bf3338be3036bd2d35bb2a34"
        "ba2832b82531b72230b61f2eb41c2db3192cb1182bae172aab162aa81529a51429a213289f12289c1127991027960f27"
        "930e26900d268d0c258a0b25870a248409248108237f08237c07227906227605217304217003206d02206a011f67001f"
    ),
    "Greys": (
        "fffffffffffffefefefefefefdfdfdfdfdfdfcfcfcfcfcfcfbfbfbfbfbfbfafafafafafaf9f9f9f9f9f9f8f8f8f8f8f8"
        "f7f7f7f7f7f7f7f7f7f6f6f6f6f6f6f5f5f5f5f5f5f4f4f4f4f4f4f3f3f3f3f3f3f2f2f2f2f2f2f1f1f1f1f1f1f0f0f0"
        "f0f0f0efefefeeeeeeeeeeeeedededececececececebebebeaeaeae9e9e9e9e9e9e8e8e8e7e7e7e7e7e7e6e6e6e5e5e5"
        "e4e4e4e4e4e4e3e3e3e2e2e2e1e1e1e1e1e1e0e0e0dfdfdfdfdfdfdedededddddddcdcdcdcdcdcdbdbdbdadadadadada"
        "d9d9d9d8d8d8d7d7d7d6d6d6d5d5d5d4d4d4d4d4d4d3d3d3d2d2d2d1d1d1d0d0d0cfcfcfcecececdcdcdcccccccccccc"
        "cbcbcbcacacac9c9c9c8c8c8c7c7c7c6c6c6c5c5c5c5c5c5c4c4c4c3c3c3c2c2c2c1c1c1c0c0c0bfbfbfbebebebebebe"
        "bdbdbdbbbbbbbababab9b9b9b8b8b8b6b6b6b5b5b5b4b4b4b3b3b3b2b2b2b0b0b0afafafaeaeaeadadadabababaaaaaa"
        "a9a9a9a8a8a8a7a7a7a5a5a5a4a4a4a3a3a3a2a2a2a0a0a09f9f9f9e9e9e9d9d9d9c9c9c9a9a9a999999989898979797"
        "9595959494949393939292929191919090908f8f8f8e8e8e8d8d8d8c8c8c8a8a8a898989888888878787868686858585"
        "8484848383838282828181817f7f7f7e7e7e7d7d7d7c7c7c7b7b7b7a7a7a797979787878777777767676757575737373"
        "7272727171717070706f6f6f6e6e6e6d6d6d6c6c6c6b6b6b6a6a6a696969686868676767666666656565646464636363"
        "6262626161616060605f5f5f5e5e5e5d5d5d5c5c5c5b5b5b5a5a5a585858575757565656555555545454535353525252"
        "5151515050504e4e4e4d4d4d4b4b4b4a4a4a4848484747474646464444444343434141414040403f3f3f3d3d3d3c3c3c"
        "3a3a3a3939393838383636363535353333333232323030302f2f2f2e2e2e2c2c2c2b2b2b292929282828272727252525"
        "2424242323232222222121211f1f1f1e1e1e1d1d1d1c1c1c1b1b1b1a1a1a181818171717161616151515141414131313"
        "1111111010100f0f0f0e0e0e0d0d0d0c0c0c0a0a0a090909080808070707060606050505030303020202010101000000"
    ),
    "tab10": (
        "1f77b4ff7f0e2ca02cd627289467bd8c564be377c27f7f7fbcbd2217becf"
    ),
}
LUTS = {name: np.frombuffer(bytes.fromhex("".join(rows)), np.uint8).reshape(-1, 3) for name, rows in _HEX.items()}

#: The colours of matplotlib's ``tab:`` names (its tab10 table) and the plain names a label is likely to give.
NAMED = {
    **{f"tab:{name}": LUTS["tab10"][i] for i, name in enumerate(("blue", "orange", "green", "red", "purple", "brown", "pink", "gray", "olive", "cyan"))},
    "tab:grey": LUTS["tab10"][7],
    "white": np.array([255, 255, 255], np.uint8),
    "black": np.array([0, 0, 0], np.uint8),
    "w": np.array([255, 255, 255], np.uint8),
    "k": np.array([0, 0, 0], np.uint8),
}


def colour_index(t: np.ndarray, n: int = 256) -> np.ndarray:
    """The table row of each normalised value ``t`` as matplotlib's Colormap picks it: ``floor(t n)``, 1 the last row, below 0 the first, above 1 the last."""
    scaled = np.asarray(t, dtype=np.float64) * n
    scaled[scaled == n] = n - 1
    with np.errstate(invalid="ignore"):
        index = np.clip(scaled, 0, n - 1).astype(np.intp)
    return index


def to_rgb8(colour) -> np.ndarray:
    """A colour in matplotlib's notation as its 8-bit RGB (3,) row, as ``round(matplotlib.colors.to_rgb(colour) * 255)``."""
    if isinstance(colour, str):
        text = colour.strip().lower()
        if text.startswith("#") and len(text) in (4, 5, 7, 9):
            digits = text[1:] if len(text) > 5 else "".join(c * 2 for c in text[1:])
            try:
                return np.frombuffer(bytes.fromhex(digits[:6]), np.uint8).copy()
            except ValueError:
                pass
        elif text in NAMED:
            return NAMED[text].copy()
        else:
            try:
                grey = float(text)
            except ValueError:
                grey = None
            if grey is not None and 0.0 <= grey <= 1.0:
                return np.full(3, round(grey * 255.0), np.uint8)
    elif isinstance(colour, (tuple, list, np.ndarray)) and len(colour) in (3, 4):
        values = np.asarray(colour, dtype=np.float64)[:3]
        if np.all((values >= 0.0) & (values <= 1.0)):
            return np.round(values * 255.0).astype(np.uint8)
    from matplotlib.colors import to_rgb  # any other name matplotlib knows (it says what is wrong with one it does not)

    return np.round(np.asarray(to_rgb(colour)) * 255.0).astype(np.uint8)


def hex_colour(rgb8) -> str:
    """An 8-bit RGB row as ``#rrggbb`` (how the page's legends name it)."""
    r, g, b = (int(v) for v in rgb8)
    return f"#{r:02x}{g:02x}{b:02x}"
