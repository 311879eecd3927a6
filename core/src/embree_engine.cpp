// placeholder while the engine lands
