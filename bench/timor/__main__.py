"""``python -m bench.timor``: see `bench.timor.compare`."""

from bench.timor.compare import main

raise SystemExit(main())
