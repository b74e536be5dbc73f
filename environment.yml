# Conda environment for dirac. The dependencies live in pyproject.toml only:
# conda provides Python and pip, pip installs the package with its extras.
#   conda env create -f environment.yml && conda activate dirac
name: dirac
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - pip
  - scikit-sparse          # CHOLMOD, the faster factorisation backend (dirac.linalg)
  - pip:
      - -e .[test,notebooks]
