# module tools
