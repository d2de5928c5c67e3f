"""``detector export --checkpoint FILE --onnx OUT.onnx``: the model as an ONNX graph."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    from ..model.kinds import KINDS

    camera_kinds = " or ".join(name for name, spec in KINDS.items() if spec.camera)
    p = sub.add_parser(
        "export",
        help=f"export a checkpoint to ONNX (image, and cameras for {camera_kinds}, as named "
             "inputs)",
        description=(
            "Write the checkpoint's detector as an ONNX graph for onnxruntime and other "
            "runtimes. Inputs: 'image' (C x H x W float32 in [0, 1], H and W dynamic; the raw "
            f"input transform and normalisation are inside the graph) and, for {camera_kinds}, "
            "'cameras' (1 x 4: iso, exposure_time_s, f_number, focal_length_mm). Outputs: "
            "'boxes' (K x 4 xyxy pixels), 'labels' (K), 'scores' (K). With --check, "
            "onnxruntime and PyTorch run the same seeded input and their detections are "
            "compared."),
    )
    p.add_argument("--checkpoint", required=True, metavar="FILE", help="a .pt from detector train")
    p.add_argument("--onnx", required=True, metavar="OUT.onnx", help="the file to write")
    p.add_argument("--height", type=int, default=400,
                   help="tracing example height in photosites (default 400; any size runs)")
    p.add_argument("--width", type=int, default=600, help="tracing example width (default 600)")
    p.add_argument("--opset", type=int, default=17, help="ONNX opset (default 17)")
    p.add_argument("--check", action="store_true",
                   help="compare onnxruntime's detections with PyTorch's on a seeded input")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..checkpoint import load_checkpoint, model_from_checkpoint
    from ..engine.export import (
        EXAMPLE_CAMERA,
        compare_detections,
        example_image,
        export_onnx,
        onnx_session,
        run_onnx,
    )
    from ..errors import InputError

    model = model_from_checkpoint(load_checkpoint(args.checkpoint), device="cpu")
    info = export_onnx(model, args.onnx, height=args.height, width=args.width, opset=args.opset)
    print(f"wrote {info['path']}: {model.kind} ({model.config['backbone']}, "
          f"{model.representation}); inputs {', '.join(info['inputs'])}; outputs "
          f"{', '.join(info['outputs'])}; opset {info['opset']}")
    if args.check:
        image = example_image(model, args.height * 3 // 4, args.width * 3 // 4, seed=1)
        cams = EXAMPLE_CAMERA if model.uses_camera else None
        reference = {k: v.numpy() for k, v in model.detect([image], cams)[0].items()}
        got = run_onnx(onnx_session(args.onnx), image.numpy(), cams)
        cmp = compare_detections(reference, got)
        print(f"check on a {tuple(image.shape)} input (not the tracing size): PyTorch "
              f"{cmp['reference']} detections, onnxruntime {cmp['candidate']}, "
              f"{cmp['matched']:.0%} of boxes matched (IoU >= 0.99, same label), max score "
              f"difference {cmp['max_score_diff']:.2e}")
        if not cmp["ok"]:
            raise InputError(f"{args.onnx}: onnxruntime's detections differ from PyTorch's")
    return 0
