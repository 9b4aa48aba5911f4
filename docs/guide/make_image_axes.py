"""Make ``image_axes.png``, the guide's picture of the image conventions:
``python docs/guide/make_image_axes.py`` (deterministic: the shipped meristem)."""
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cellnet  # noqa: E402
from cellnet.data import meristem_image  # noqa: E402
from cellnet.io.drawing import draw_tissue  # noqa: E402


def main():
    labels, spacing = meristem_image()
    net = cellnet.from_label_image(labels, spacing=spacing)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.4), constrained_layout=True)
    shown = np.where(labels > 0, labels % 17, np.nan)
    a1.imshow(shown, cmap="tab20", interpolation="nearest")
    a1.set(xlabel="column (axis 1)", ylabel="row (axis 0)",
           title="imshow(labels): the image, indexed [row, col]")
    draw_tissue(net, net.position[:, 1], ax=a2, label="y", units="um", length_unit="um")
    summit = int(np.argmin(net.position[:, 1]))
    x, y = net.position[summit]
    a2.annotate(f"position ({x:.0f}, {y:.0f}) um", (x, y), xytext=(40.0, 12.0),
                arrowprops=dict(arrowstyle="->"), fontsize=9)
    a2.set_title("from_label_image: x = (col + 1/2) dx, y = (row + 1/2) dy")
    out = pathlib.Path(__file__).with_name("image_axes.png")
    fig.savefig(out, dpi=80)
    return out


if __name__ == "__main__":
    print(main())
