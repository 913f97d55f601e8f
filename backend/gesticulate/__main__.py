from gesticulate.cli import main

raise SystemExit(main())
