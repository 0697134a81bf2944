"""The scenes shipped with gridisc (installed as the package ``gridisc.scenes``)."""
