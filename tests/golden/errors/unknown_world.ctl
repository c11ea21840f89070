world contur
