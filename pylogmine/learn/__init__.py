"""Part I of the thesis: learning the continuous parameters of actions from the dataset views.

- `ActionPolicy`: a scikit-learn-style policy per action (fit on a dataset frame, predict parameters, save/load);
- `run_learning`: the whole flow (sweep or fast models over the feature sets, clustering, goal features, states);
- `ParamClusterer` / `run_all`: the ten clustering algorithms of Appendix B on the mirrored parameters.
"""

from .clustering import ALGORITHMS, ParamClusterer, run_all
from .config import LearnConfig, load_config
from .features import FeatureSet
from .flow import (
           LearnResult,
           best_by_team,
           evaluate_group,
           evaluate_groups,
           run_learning,
)
from .policy import ActionPolicy, FeaturePipeline

__all__ = ["ALGORITHMS", "ActionPolicy", "FeaturePipeline", "FeatureSet", "LearnConfig", "LearnResult",
           "ParamClusterer", "best_by_team", "evaluate_group", "evaluate_groups", "load_config", "run_all",
           "run_learning"]
