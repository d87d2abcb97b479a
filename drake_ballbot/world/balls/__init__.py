"""The ball kinds and their physics: the inflated ball's contact
(inflated.py) and the FEM ball (deformable.py) with its rigid-layout state
(deformable_state.py)."""
