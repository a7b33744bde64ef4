"""GroundingDINO through transformers' zero-shot object detection API (optional extra).

Install with ``pip install 'hammr[vision]'`` (torch, transformers, pillow). torch and
transformers are imported lazily, only in this module, the first time a detector loads. The
model is loaded from a local folder or a model id (``"IDEA-Research/grounding-dino-tiny"``);
with ``HF_HUB_OFFLINE=1`` a model id resolves only from the local cache.

On a CPU the real grounding-dino-tiny takes seconds per frame, so it is not the default
detector; :func:`build_tiny_grounding_dino` writes a small random-weight model (no download)
for tests and for timing the code path.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from hammr.backend import Observation
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception.detector import Detection2D
from hammr.perception.phrases import parse_prompt

__all__ = ["GroundingDinoDetector", "build_tiny_grounding_dino"]

DEFAULT_MODEL = "IDEA-Research/grounding-dino-tiny"


def _import_backend() -> tuple[Any, Any]:
    try:
        import torch
        import transformers
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise PerceptionError(
            "GroundingDinoDetector needs torch and transformers; install 'hammr[vision]'."
        ) from exc
    return torch, transformers


class GroundingDinoDetector:
    """Open-vocabulary 2D detector: GroundingDINO via ``AutoModelForZeroShotObjectDetection``.

    Args:
        model: a local model folder or a hub model id.
        device: torch device string, ``"cpu"`` or ``"cuda"``/``"cuda:0"``.
        threshold: minimum box score in [0, 1].
        text_threshold: minimum token score for a label in [0, 1].
        max_detections: keep at most this many boxes per frame, best first.

    The model loads on the first :meth:`detect` (or :meth:`load`). Boxes come back in pixels of
    the input image, clipped to it; the detector gives no masks.
    """

    def __init__(
        self,
        model: str | os.PathLike[str] = DEFAULT_MODEL,
        *,
        device: str = "cpu",
        threshold: float = 0.3,
        text_threshold: float = 0.25,
        max_detections: int = 20,
    ) -> None:
        for name, value in (("threshold", threshold), ("text_threshold", text_threshold)):
            if not (isinstance(value, (int, float)) and 0.0 <= float(value) <= 1.0):
                raise InvalidInputError(f"{name} must be a number in [0, 1], got {value!r}.")
        if not isinstance(max_detections, int) or max_detections < 1:
            raise InvalidInputError("max_detections must be a positive integer.")
        if not isinstance(device, str) or not (
            device == "cpu" or device.startswith("cuda") or device == "mps"
        ):
            raise InvalidInputError("device must be 'cpu', 'mps', 'cuda' or 'cuda:<index>'.")
        self.model_name = str(model)
        self.device = device
        self.threshold = float(threshold)
        self.text_threshold = float(text_threshold)
        self.max_detections = max_detections
        self._model: Any = None
        self._processor: Any = None

    def load(self) -> None:
        """Load processor and model now (otherwise the first :meth:`detect` does)."""
        if self._model is not None:
            return
        torch, transformers = _import_backend()
        local = Path(self.model_name).is_dir()
        try:
            processor = transformers.AutoProcessor.from_pretrained(self.model_name)
            model = transformers.AutoModelForZeroShotObjectDetection.from_pretrained(
                self.model_name
            )
        except (OSError, ValueError) as exc:  # missing files, or a folder that is no model
            where = "folder" if local else "model id (cached or downloadable)"
            raise PerceptionError(
                f"Could not load GroundingDINO from {self.model_name!r}; pass a model {where}."
            ) from exc
        model.eval()
        self._model = model.to(torch.device(self.device))
        self._processor = processor

    def detect(self, observation: Observation, prompt: str) -> list[Detection2D]:
        """Boxes for the prompt's phrases in ``observation.rgb``, best first."""
        queries = parse_prompt(prompt)
        rgb = observation.rgb
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise InvalidInputError("observation.rgb must be an (H, W, 3) uint8 image.")
        self.load()
        torch, _ = _import_backend()
        from PIL import Image

        text = " . ".join(q.phrase for q in queries) + " ."
        h, w = rgb.shape[:2]
        inputs = self._processor(images=Image.fromarray(rgb), text=text, return_tensors="pt")
        inputs = inputs.to(self._model.device)
        with torch.inference_mode():
            outputs = self._model(**inputs)
        result = self._processor.post_process_grounded_object_detection(
            outputs,
            input_ids=inputs["input_ids"],
            threshold=self.threshold,
            text_threshold=self.text_threshold,
            target_sizes=[(h, w)],
        )[0]
        known = {q.phrase: q for q in queries}
        scores = result["scores"].detach().cpu().numpy().astype(np.float64)
        boxes = result["boxes"].detach().cpu().numpy().astype(np.float64)
        labels = list(result["text_labels"])
        dets: list[Detection2D] = []
        for i in np.argsort(-scores)[: self.max_detections]:
            phrase = self._match_phrase(str(labels[i]), known)
            if phrase is None:
                continue
            x0, y0, x1, y1 = boxes[i]
            bx = (
                int(np.clip(np.floor(x0), 0, w - 1)),
                int(np.clip(np.floor(y0), 0, h - 1)),
                int(np.clip(np.ceil(x1), 1, w)),
                int(np.clip(np.ceil(y1), 1, h)),
            )
            if not (bx[0] < bx[2] and bx[1] < bx[3]):
                continue
            q = known[phrase]
            score = float(np.clip(scores[i], 0.0, 1.0))
            dets.append(Detection2D(phrase=phrase, box=bx, score=score, kind=q.kind))
        return dets

    @staticmethod
    def _match_phrase(label: str, known: dict[str, Any]) -> str | None:
        """The prompt phrase a model label answers (labels are spans of the prompt's tokens).

        Special tokens are dropped; a label spanning several phrases answers the first phrase
        whose words it holds most of.
        """
        text = re.sub(r"\[(?:CLS|SEP|PAD|UNK|MASK)\]", " ", label, flags=re.IGNORECASE)
        fragments = [" ".join(f.lower().split()) for f in text.split(".")]
        fragments = [f for f in fragments if f]
        for f in fragments:
            if f in known:
                return f
        best: str | None = None
        best_overlap = 0
        words = {w for f in fragments for w in f.split()}
        for phrase in known:
            overlap = len(words & set(phrase.split()))
            if overlap > best_overlap:
                best, best_overlap = phrase, overlap
        return best


_TINY_VOCAB_WORDS = [
    "red",
    "maroon",
    "lime",
    "green",
    "blue",
    "navy",
    "yellow",
    "cyan",
    "magenta",
    "silver",
    "gray",
    "grey",
    "orange",
    "olive",
    "purple",
    "teal",
    "azure",
    "violet",
    "rose",
    "black",
    "white",
    "pink",
    "cube",
    "block",
    "sphere",
    "ball",
    "target",
    "button",
    "lift",
    "zone",
    "rubbish",
    "crumpled",
    "paper",
    "tomato",
    "bin",
    "plate",
    "plane",
    "square",
    "trash",
    "can",
    "the",
    "a",
    "of",
    "and",
]


def build_tiny_grounding_dino(folder: str | os.PathLike[str], *, seed: int = 0) -> Path:
    """Write a small random-weight GroundingDINO model + processor to ``folder`` (offline).

    The model has the real architecture at toy width (Swin embed 16, d_model 32, 10 queries,
    images resized to 240 x 320) and a BERT tokenizer whose special ids match what the model
    expects ([CLS]=101, [SEP]=102, "."=1012, "?"=1029). Random weights give random boxes and
    labels: use it to exercise and time the code path, never to judge accuracy.
    """
    torch, transformers = _import_backend()
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    vocab = ["[PAD]"] + [f"[unused{i}]" for i in range(1, 100)]
    vocab += ["[UNK]", "[CLS]", "[SEP]", "[MASK]"]  # ids 100..103
    filler = [f"[filler{i}]" for i in range(104, 1012)]
    vocab += [*filler, "."]  # id 1012
    vocab += [*(f"[filler{i}]" for i in range(1013, 1029)), "?"]  # id 1029
    vocab += [*sorted(set(_TINY_VOCAB_WORDS)), ",", "-"]
    vocab_file = out / "vocab.txt"
    vocab_file.write_text("\n".join(vocab) + "\n", encoding="utf-8")
    tokenizer = transformers.BertTokenizerFast.from_pretrained(str(out), do_lower_case=True)
    if tokenizer.convert_tokens_to_ids(["[CLS]", "[SEP]", ".", "?"]) != [101, 102, 1012, 1029]:
        raise PerceptionError("The tiny tokenizer's special ids do not match GroundingDINO's.")
    image_processor = transformers.GroundingDinoImageProcessorPil(
        size={"shortest_edge": 240, "longest_edge": 320}
    )
    processor = transformers.GroundingDinoProcessor(
        image_processor=image_processor, tokenizer=tokenizer
    )
    text_config = transformers.BertConfig(
        vocab_size=len(vocab),
        hidden_size=32,
        num_hidden_layers=1,
        num_attention_heads=2,
        intermediate_size=64,
        max_position_embeddings=64,
    )
    backbone_config = transformers.SwinConfig(
        image_size=224,
        embed_dim=16,
        depths=[1, 1, 1, 1],
        num_heads=[1, 1, 2, 2],
        window_size=7,
        out_features=["stage2", "stage3", "stage4"],
        out_indices=[2, 3, 4],
    )
    config = transformers.GroundingDinoConfig(
        backbone_config=backbone_config,
        text_config=text_config,
        d_model=32,
        encoder_layers=1,
        decoder_layers=2,
        encoder_ffn_dim=64,
        decoder_ffn_dim=64,
        encoder_attention_heads=2,
        decoder_attention_heads=2,
        num_queries=10,
        max_text_len=32,
        num_feature_levels=4,
    )
    torch.manual_seed(seed)
    model = transformers.GroundingDinoForObjectDetection(config)
    model.save_pretrained(out)
    processor.save_pretrained(out)
    return out
