# Copyright 2026 The rectifier_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The matplotlib back end of every figure (Agg: no display) and the one PNG writer."""

import io
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ['plt', 'save']


def save(fig, path, dpi=110, colors=None):
    """
    Write ``fig`` as a PNG at ``path`` (parent folders created), close it, return the path.

    ``colors`` (at most 256) stores a palette PNG of that many colours
    (median cut): about a quarter of the size for figures of filled contours.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if colors is None:
        fig.savefig(path, dpi=dpi, bbox_inches='tight')
    else:
        from PIL import Image
        buffer = io.BytesIO()
        fig.savefig(buffer, format='png', dpi=dpi, bbox_inches='tight')
        buffer.seek(0)
        with Image.open(buffer) as image:
            palette = image.convert('RGB').quantize(colors=int(colors),
                                                    method=Image.Quantize.MEDIANCUT)
        palette.save(path, optimize=True)
    plt.close(fig)
    return str(path)
